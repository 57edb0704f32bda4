// The page's file reader: the C line scanner (trical_scan_text, in trical.wasm) gives every line's
// shape and the bytes of its numbers; the decisions on top of it are a port of the CLI's reader
// (python/trical/table.py: the data rows are the lines of the most common shape, the header, the
// skipped lines; columns.py: the columns by name for the sensor, or by position, the question when
// they are ambiguous; timebase.py: the rate from a time column or a preamble line). tests/web
// compares this reader with the CLI's on a corpus of files (columns, rows, messages). Flight logs
// (DataFlash .bin, ULog), which it does not read, it refuses naming the CLI.
import { fmt, pyRepr } from "./pyfmt.js";
import { recordsAsRows } from "./records.js";

export class InputFileError extends Error {}

const BINARY = new Uint8Array(256);
for (const b of [...Array(9).keys(), ...Array.from({ length: 13 }, (_, k) => 14 + k), 28, 29, 30, 31, 0x7f, 0xfe, 0xff]) BINARY[b] = 1;
const MAX_LINE_BYTES = 1 << 16;
const BINARY_RE = new RegExp("[" + [...BINARY.keys()].filter((c) => BINARY[c]).map((c) => "\\x" + c.toString(16).padStart(2, "0")).join("") + "]");
function longestLine(b) {
  let longest = 0;
  for (let s = 0, e = b.indexOf(10); e >= 0; s = e + 1, e = b.indexOf(10, s)) longest = Math.max(longest, e - s);
  return longest;
}

const latin1 = (bytes) => {
  let s = "";
  for (let i = 0; i < bytes.length; i += 8192) s += String.fromCharCode.apply(null, bytes.subarray(i, i + 8192));
  return s;
};
const utf8 = new TextDecoder("utf-8", { fatal: true });
export function decodeLine(bytes) {
  try { return utf8.decode(bytes); } catch (e) { return latin1(bytes); }
}

const NUMBER_RE = /[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf(?:inity)?)\b/gi;
const isNumber = (t) => /^\s*[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf|infinity)\s*$/i.test(t);
const toNumber = (t) => {
  const s = t.trim().toLowerCase().replace(/^\+/, "");
  if (/^-?nan$/.test(s)) return NaN;
  if (/^-?inf(inity)?$/.test(s)) return s[0] === "-" ? -Infinity : Infinity;
  return parseFloat(s);
};

function pyStrip(s) { return s.replace(/^[ \t\n\r\x0b\x0c\x1c-\x1f\x85\xa0]+|[ \t\n\r\x0b\x0c\x1c-\x1f\x85\xa0]+$/g, ""); }
function bytesStrip(s) { return s.replace(/^[ \t\n\r\x0b\x0c]+|[ \t\n\r\x0b\x0c]+$/g, ""); }

function split(line, delimiter) {
  if (delimiter === null) return line.split(/\s+/).filter((x) => x !== "");
  const fields = line.split(delimiter).map(pyStrip);
  while (fields.length > 1 && fields[fields.length - 1] === "") fields.pop();
  return fields;
}

function rowKey(shape) {
  const s = bytesStrip(shape);
  for (const d of [",", ";", "\t"]) {
    if (s.includes(d)) {
      return s.split(d).map(bytesStrip).map((f) => (f.includes("a") && !f.includes("0") && !f.includes("x") ? "a" : f)).join(d);
    }
  }
  return s;
}

function matchKey(label, shape, layout) {
  let key = rowKey(shape);
  if (layout !== "columns") key = key.replace(/ /g, "");
  return label + "\0" + key;
}

function columnsLayout(key) {
  for (const d of [",", ";", "\t"]) {
    if (key.includes(d)) {
      const fields = key.split(d).map(bytesStrip);
      while (fields.length > 1 && fields[fields.length - 1] === "") fields.pop();
      if (fields.every((f) => ["0", "a", "x", ""].includes(f))) return [d, fields, "."];
      break;
    }
  }
  if (key.includes("0,0")) { // a European spreadsheet: 1,25;-3,5
    for (const d of [";", "\t", null]) {
      if (d === null || key.includes(d)) {
        const fields = (d === null ? key.split(/[ \t\n\r\x0b\x0c]+/).filter((f) => f !== "") : key.split(d)).map(bytesStrip);
        while (fields.length > 1 && fields[fields.length - 1] === "") fields.pop();
        return fields.every((f) => ["0", "a", "x", "", "0,0"].includes(f)) ? [d, fields.map((f) => (f === "0,0" ? "0" : f)), ","] : null;
      }
    }
  }
  const fields = key.split(/[ \t\n\r\x0b\x0c]+/).filter((f) => f !== "");
  if (fields.length && fields.every((f) => ["0", "a", "x"].includes(f))) return [null, fields, "."];
  return null;
}

const LABEL_RE = /^[ \t]*([A-Za-z][A-Za-z0-9_]*)[ \t]*:(?=[ \t]*[-+.0-9])/;
export const MOTIONCAL_NAMES = ["ax", "ay", "az", "gx", "gy", "gz", "mx", "my", "mz"];
export const MOTIONCAL_UNITS = { Raw: { mag: "0.1 uT", accel: "1/8192 g" }, Uni: { mag: "uT", accel: "m/s^2" } };

// ------------------------------------------------------------------------------------- the table

// UTF-16 text with its byte-order mark (PowerShell's >) as UTF-8; other bytes as they are: a serial log
// that starts with 0xFF 0xFE noise stays bytes, its decoded text being not text (table.py _utf16).
function utf16(bytes) {
  const le = bytes[0] === 0xff && bytes[1] === 0xfe, be = bytes[0] === 0xfe && bytes[1] === 0xff;
  if (!(le || be) || bytes.length % 2) return bytes;
  let text;
  try { text = new TextDecoder(le ? "utf-16le" : "utf-16be", { fatal: true }).decode(bytes); } catch (e) { return bytes; }
  const head = Array.from(text.slice(0, 8192)).slice(0, 4096); // the first 4096 code points, as Python counts
  if (head.filter((ch) => ch < "\x80").length < 0.9 * head.length) return bytes;
  return new TextEncoder().encode(text);
}

// The table of a file's bytes (label names it in messages): {names, values (rows of ncols), lineNumbers,
// numeric, delimiter, layout, skipped, header_line, garbled, labels, cut, preamble}.
export function readTable(core, label, bytes) {
  const [b, garbled, text] = normalized(label, bytes);
  const rows = recordsAsRows(text);
  if (rows === null) return tableOf(core, label, b, garbled, ".", text);
  const t = tableOf(core, label, Uint8Array.from(rows, (ch) => ch.charCodeAt(0)), garbled, ".");
  t.records = "ROS echo";
  return t;
}

// The bytes as the reader scans them (table.py _text): UTF-16 as UTF-8, no byte-order mark, LF line
// ends, a final LF; damaged lines (binary bytes, too long) emptied and returned as {line: why}; and the
// bytes as Latin-1 text: [bytes, garbled, text].
function normalized(label, bytes) {
  let b = utf16(bytes);
  if (b[0] === 0xef && b[1] === 0xbb && b[2] === 0xbf) b = b.subarray(3);
  // CRLF and CR line ends as LF; a last line without LF gets one
  if (b.indexOf(13) >= 0) {
    const out = new Uint8Array(b.length);
    let k = 0;
    for (let i = 0; i < b.length; i++) {
      if (b[i] === 13) { out[k++] = 10; if (b[i + 1] === 10) i++; } else out[k++] = b[i];
    }
    b = out.subarray(0, k);
  }
  if (b.length === 0 || b[b.length - 1] !== 10) {
    const out = new Uint8Array(b.length + 1);
    out.set(b);
    out[b.length] = 10;
    b = out;
  }
  // damaged lines (binary bytes, too long): skipped and counted (one pass over the bytes)
  const garbled = new Map();
  let text = latin1(b);
  if (BINARY_RE.test(text) || longestLine(b) > MAX_LINE_BYTES) {
    let start = 0, nbin = 0, binBytes = 0, nlines = 0, bin = false;
    for (let i = 0; i < b.length; i++) {
      const c = b[i];
      if (c === 10) {
        nlines++;
        if (bin) { garbled.set(nlines, "binary bytes"); nbin++; } else if (i - start > MAX_LINE_BYTES) garbled.set(nlines, `longer than ${MAX_LINE_BYTES} bytes`);
        bin = false;
        start = i + 1;
      } else if (BINARY[c]) { bin = true; binBytes++; }
    }
    if (nbin && (nbin * 4 >= nlines || binBytes * 20 >= b.length)) {
      throw new InputFileError(`${label}: a binary file, not a text log (a flight log? 'trical calibrate' reads DataFlash .bin and ULog .ulg)`);
    }
    if (garbled.size) {
      // damaged lines become empty lines: the line numbers stay those of the file
      const out = new Uint8Array(b.length);
      let k = 0, line = 1;
      start = 0;
      for (let i = 0; i < b.length; i++) {
        if (b[i] !== 10) continue;
        if (!garbled.has(line)) { out.set(b.subarray(start, i), k); k += i - start; }
        out[k++] = 10;
        line++;
        start = i + 1;
      }
      b = out.subarray(0, k);
      text = latin1(b);
    }
  }
  return [b, garbled, text];
}

// The table of normalised bytes (latin: them as Latin-1, when the caller has it); decimal "," when their numbers
// were made C-locale numbers already.
function tableOf(core, label, b, garbled, decimal, latin = latin1(b)) {
  let all = latin;
  // MotionCal's lines (Raw: and Uni:, the same readings in two units): one kind is read (Raw: when
  // present), the other's lines made comments (table.py _Block), counted among the labels
  let motioncal = null, otherKind = 0;
  if (all.includes("Raw:") || all.includes("Uni:")) {
    motioncal = /^[ \t]*Raw:/m.test(all) ? "Raw" : /^[ \t]*Uni:/m.test(all) ? "Uni" : null;
    if (motioncal !== null) {
      const other = new RegExp(`^(?=[ \\t]*${motioncal === "Raw" ? "Uni" : "Raw"}:)`, "gm");
      const marked = all.replace(other, () => { otherKind++; return "#"; });
      if (otherKind) { all = marked; b = Uint8Array.from(marked, (ch) => ch.charCodeAt(0)); }
    }
  }
  const text = core.scan(b); // {shapes: [string per line], numbers: Uint8Array}
  const shapes = text.shapes;
  const nlines = shapes.length;
  const lineEnds = [];
  for (let i = b.indexOf(10); i >= 0; i = b.indexOf(10, i + 1)) lineEnds.push(i);
  const lineBytes = (i) => b.subarray(i > 0 ? lineEnds[i - 1] + 1 : 0, lineEnds[i]);
  const lineText = (i) => decodeLine(lineBytes(i));
  // labelled prints
  const lineLabel = new Map();
  for (let i = 0; i < nlines; i++) {
    if (shapes[i].includes(":")) {
      const m = LABEL_RE.exec(latin1(lineBytes(i)));
      if (m) lineLabel.set(i, m[1]);
    }
  }
  const keyed = shapes.map((s, i) => (lineLabel.has(i) ? lineLabel.get(i) + "\0" + s : s));
  const counts = new Map();
  for (const s of keyed) counts.set(s, (counts.get(s) || 0) + 1);
  const parts = new Map(), stripped = new Map();
  const totals = new Map();
  for (const [s, k] of counts) {
    const z = s.indexOf("\0");
    const p = z >= 0 ? [s.slice(0, z), s.slice(z + 1)] : ["", s];
    parts.set(s, p);
    stripped.set(s, bytesStrip(p[1]));
    const tk = p[0] + "\0" + rowKey(p[1]);
    totals.set(tk, (totals.get(tk) || 0) + k);
  }
  let blank = 0, comment = 0;
  for (const [s, k] of counts) {
    if (stripped.get(s) === "") blank += k;
    else if (stripped.get(s).startsWith("#")) comment += k;
  }
  if (blank + comment === nlines) {
    if (garbled.size) {
      const first = Math.min(...garbled.keys());
      throw new InputFileError(`${label}: no data rows: every line is damaged (line ${first}: ${garbled.get(first)})`);
    }
    throw new InputFileError(`${label}: empty file (no data rows)`);
  }
  let best = null;
  const cmp = (a, c) => (a < c ? -1 : a > c ? 1 : 0);
  for (const [tk, k] of totals) {
    const z = tk.indexOf("\0");
    const name = tk.slice(0, z), key = tk.slice(z + 1);
    if (!key.includes("0") || key.startsWith("#")) continue;
    const cand = [k, key.split("0").length - 1, name, key];
    if (best === null || cand[0] > best[0] || (cand[0] === best[0] && (cand[1] > best[1] ||
        (cand[1] === best[1] && (cmp(cand[2], best[2]) > 0 || (cand[2] === best[2] && cmp(cand[3], best[3]) > 0)))))) best = cand;
  }
  if (best === null) throw new InputFileError(`${label}: no numeric data rows (only text lines)`);
  const [, , dataLabel, bestKey] = best;
  let layoutCols = columnsLayout(bestKey);
  const toks = bestKey.match(/[0ax]/g) || [];
  const half = Math.floor(toks.length / 2);
  const kv = toks.length % 2 === 0 && toks.every((t, i) => (i % 2 === 0 ? t === "a" : t === "0"));
  if (layoutCols !== null && layoutCols[0] === null && kv && half > 0) layoutCols = null;
  let layout, delimiter, kinds, point = ".";
  if (layoutCols !== null) {
    layout = "columns";
    [delimiter, kinds, point] = layoutCols;
  } else {
    delimiter = null;
    kinds = toks.filter((t) => t === "0");
    layout = kv ? "key-value" : "tuple";
  }
  const key = matchKey(dataLabel, bestKey, layout);
  const match = new Map();
  for (const s of counts.keys()) match.set(s, matchKey(parts.get(s)[0], parts.get(s)[1], layout) === key);
  if (point === "," && decimal === ".") {
    // read again with the numbers in the C locale: the data rows, and every line of numbers only or
    // with a decimal comma in it (damaged and cut rows), keep their line numbers
    const convert = new Map();
    for (const s of counts.keys()) {
      const st = stripped.get(s);
      convert.set(s, match.get(s) || (st !== "" && (st.includes("0,0") || !/[ax]/.test(st))));
    }
    return tableOf(core, label, decimalCommaText(label, b, keyed.map((s) => convert.get(s))), garbled, ",");
  }
  const ncols = kinds.length;
  const numeric = [];
  kinds.forEach((k, j) => { if (k === "0") numeric.push(j); });
  let ndata = 0;
  for (const [s, k] of counts) if (match.get(s)) ndata += k;
  let total = nlines - blank - otherKind;
  // the second pass: the rows
  let first = null, firstRow = null, header = null, headerText = "";
  const skipped = [];
  const labels = new Map();
  if (otherKind) labels.set(motioncal === "Raw" ? "Uni" : "Raw", otherKind);
  const cut = [], cutLines = [];
  let ncut = 0, after = null;
  const rowLines = [];    // line index of each row (data or damaged)
  const damagedRows = new Map(); // line index -> fields
  const skip = (i) => {
    skipped.push(i + 1);
    if (first !== null && i > first && after === null) after = i + 1;
  };
  const headerAt = (i) => { if (firstRow === null) { header = i; headerText = lineText(i); } };
  for (let i = 0; i < nlines; i++) {
    const s = keyed[i];
    if (match.get(s)) {
      if (first === null) first = i;
      if (firstRow === null) firstRow = i;
      rowLines.push(i);
      continue;
    }
    const st = stripped.get(s);
    if (st === "") continue;
    if (st.startsWith("#")) { skip(i); continue; }
    if (lineLabel.has(i) && lineLabel.get(i) !== dataLabel) {
      labels.set(lineLabel.get(i), (labels.get(lineLabel.get(i)) || 0) + 1);
      headerAt(i);
      skip(i);
      continue;
    }
    const t = pyStrip(lineText(i));
    if (layout === "columns") {
      const fields = split(t, delimiter);
      if (fields.length === ncols) {
        const parsed = numeric.filter((j) => isNumber(fields[j])).length;
        if (parsed * 2 >= numeric.length && parsed > 0) {
          damagedRows.set(i, fields);
          rowLines.push(i);
          if (firstRow === null) firstRow = i;
          continue;
        }
      } else if (st.includes("0") && !st.includes("a") && !st.includes("x") && first !== null && i > first) {
        ncut++;
        if (cutLines.length < SAMPLE_ROWS) cutLines.push(i);
        if (cut.length <= Math.max(1, Math.floor(ndata / 100))) {
          cut.push([i + 1, `${fields.length} field${fields.length !== 1 ? "s" : ""} where the data rows have ${ncols} (is the line cut short or is it a second header?)`]);
        }
      }
    } else if (!st.includes("a") && !st.includes("x") && st.includes("0") && first !== null && i > first && (st.split("0").length - 1) !== ncols) {
      const k = st.split("0").length - 1;
      ncut++;
      if (cutLines.length < SAMPLE_ROWS) cutLines.push(i);
      if (cut.length <= Math.max(1, Math.floor(ndata / 100))) {
        cut.push([i + 1, `${k} number${k !== 1 ? "s" : ""} where the data rows have ${ncols} (is the line cut short?)`]);
      }
    }
    headerAt(i);
    skip(i);
  }
  const dataLines = () => rowLines.filter((i) => !damagedRows.has(i)).slice(0, SAMPLE_ROWS);
  if (ncut > Math.max(1, Math.floor(ndata / 100))) {
    if (delimiter === "," || delimiter === null) thousandsSeparators(label, cutLines.concat(dataLines().slice(0, 100)).slice(0, SAMPLE_ROWS), lineText);
    const [line, what] = cut[0];
    throw new InputFileError(`${label}, line ${line}: ${what}; ${ncut} such lines`);
  }
  // the values: the scanner's numbers of the data rows, read by strtod in the core's wasm
  const nrows = rowLines.length;
  const values = new Float64Array(nrows * ncols).fill(NaN);
  const k0 = numeric.length;
  const dataIdx = rowLines.filter((i) => !damagedRows.has(i));
  {
    // the numbers of the data rows alone: every other line blanked (most lines are data rows)
    const blanked = text.numbers;
    const isData = new Uint8Array(nlines);
    for (const i of dataIdx) isData[i] = 1;
    for (let i = 0; i < nlines; i++) if (!isData[i]) blanked.fill(32, i > 0 ? lineEnds[i - 1] + 1 : 0, lineEnds[i]);
    const flat = k0 ? core.parseNumbers(blanked, dataIdx.length * k0 + 1) : new Float64Array(0);
    if (flat.length === dataIdx.length * k0) {
      let q = 0;
      rowLines.forEach((i, row) => {
        if (damagedRows.has(i)) return;
        for (const j of numeric) values[row * ncols + j] = flat[q++];
      });
    } else {
      rowLines.forEach((i, row) => {
        if (damagedRows.has(i)) return;
        const t = lineText(i);
        const fields = layout === "columns" ? split(pyStrip(t), delimiter) : t.match(NUMBER_RE) || [];
        numeric.forEach((j, col) => {
          const f = layout === "columns" ? fields[j] : fields[col];
          if (f !== undefined && isNumber(f)) values[row * ncols + j] = toNumber(f);
        });
      });
    }
    rowLines.forEach((i, row) => {
      if (!damagedRows.has(i)) return;
      const fields = damagedRows.get(i);
      for (const j of numeric) if (fields[j] !== undefined && isNumber(fields[j])) values[row * ncols + j] = toNumber(fields[j]);
    });
  }
  // the header
  let names = null, headerIndex = null;
  if (header !== null) {
    let t = pyStrip(headerText);
    if (layout === "columns") {
      if (delimiter === null) t = t.replace(/\s*[\[(<{][^\])>}]*[\])>}]/g, "");
      const fields = split(t, delimiter);
      if (fields.length === ncols && !numeric.some((j) => isNumber(fields[j]))) {
        names = fields.map((f, j) => (f ? f : String(j)));
        headerIndex = header;
      } else if (delimiter === "," && !fields.some(isNumber)) { // a header of fewer fields
        thousandsSeparators(label, dataLines(), lineText);
      }
    }
  }
  if (layout === "key-value" && rowLines.length) {
    const words = lineText(rowLines[0]).match(/(?<![\w.])[A-Za-z_\u0080-\uffff][\w\u0080-\uffff]*/g) || [];
    const keys = words.filter((w) => !isNumber(w));
    if (keys.length === ncols && new Set(keys).size === ncols) names = keys;
  }
  let skippedOut = skipped;
  if (headerIndex !== null) {
    skippedOut = skipped.filter((k) => k !== headerIndex + 1);
    total -= 1;
  }
  if (2 * nrows < total) {
    const bad = after !== null ? after : skippedOut[0];
    const q = pyStrip(lineText(bad - 1)).slice(0, 60);
    throw new InputFileError(`${label}: mostly not sensor data: ${nrows} of ${total} lines are data rows like line ` +
      `${first + 1}; line ${bad} is not: ${pyRepr(q)}`);
  }
  if (motioncal !== null && names === null && ncols === MOTIONCAL_NAMES.length) names = [...MOTIONCAL_NAMES];
  const preamble = skippedOut.filter((k) => k < rowLines[0] + 1 && !pyStrip(lineText(k - 1)).startsWith("#"))
    .map((k) => [k, pyStrip(lineText(k - 1))]);
  const rowValues = (text) => {
    const v = new Array(ncols).fill(NaN);
    const t = pyStrip(text);
    if (layout === "columns") {
      const fields = split(t, delimiter);
      for (const j of numeric) if (j < fields.length && isNumber(fields[j])) v[j] = toNumber(fields[j]);
    } else {
      (t.match(NUMBER_RE) || []).forEach((f, col) => { if (col < numeric.length) v[numeric[col]] = toNumber(f); });
    }
    return v;
  };
  return {
    key, motioncal, decimal, records: null, matchKeyOf: (lab, shape) => matchKey(lab, shape, layout), rowValues,
    source: label, names, values, rows: nrows, ncols, lineNumbers: rowLines.map((i) => i + 1), numeric, delimiter, layout,
    skipped: skippedOut, headerLine: headerIndex === null ? null : headerIndex + 1, garbled, labels,
    cut: cut.map((c) => c[0]), damaged: damagedRows, preamble, lineText: (k) => pyStrip(lineText(k - 1)),
    column: (j) => Float64Array.from({ length: nrows }, (_, r) => values[r * ncols + j]),
    columnLabel: (j) => (names !== null ? names[j] : String(j)),
  };
}

const SAMPLE_ROWS = 200; // data rows and rows cut short looked at for thousands separators (their first ones)
const THOUSANDS_DOT = /^[-+]?\d{1,3}(?:\.\d{3})+(?:,\d+)?$/;
const DOTTED = /[-+]?[\d.]*\.[\d.]*(?:,\d+)?/g;
const THOUSANDS_COMMA = /(?<![\d.])[-+]?\d{1,3}(?:,\d{3})+\.\d+/;

// A live line of a decimal-comma table in the C locale, as Table.row_values reads it (16.384,5 -> 16384.5),
// or null when a '.' in it is not between groups of three digits (a damaged line).
export function decimalPoint(text) {
  if (!(text.match(DOTTED) || []).every((token) => THOUSANDS_DOT.test(token))) return null;
  return text.replaceAll(".", "").replaceAll(",", ".");
}

// Refuses, with that cause, numbers with thousands separators in a file whose fields ',' separates as
// well (16,384.25,-1,022.75): the fields cannot be told apart. lines: the indices of the data rows and
// rows cut short to look at (table.py _thousands_separators).
function thousandsSeparators(label, lines, lineText) {
  const hits = [];
  for (const i of lines.slice(0, 200)) {
    const m = THOUSANDS_COMMA.exec(lineText(i));
    if (m) hits.push([i, m[0]]);
  }
  if (hits.length * 2 >= Math.min(lines.length, 200)) {
    const [i, example] = hits[0];
    throw new InputFileError(`${label}, line ${i + 1}: the numbers have thousands separators (${pyRepr(example)}) and ',' also ` +
      "separates the fields, so the fields cannot be told apart: save the file without thousands separators");
  }
}

// The bytes with the numbers of the lines convert says (a flag a line) in the C locale: ',' the decimal
// point, '.' only between groups of thousands (removed); a '.' anywhere else in those lines is refused,
// the numbers not being readable one way (table.py _decimal_comma_text).
function decimalCommaText(label, b, convert) {
  const out = new Uint8Array(b.length);
  let k = 0;
  for (let i = 0, start = 0; start < b.length; i++) {
    const end = b.indexOf(10, start);
    const line = b.subarray(start, end);
    if (convert[i]) {
      if (line.indexOf(46) >= 0) {
        const us = THOUSANDS_COMMA.exec(decodeLine(line));
        if (us) {
          throw new InputFileError(`${label}, line ${i + 1}: the numbers have thousands separators (${pyRepr(us[0])}): ` +
            "save the file without thousands separators");
        }
        for (const token of latin1(line).match(DOTTED) || []) {
          if (!THOUSANDS_DOT.test(token)) {
            throw new InputFileError(`${label}, line ${i + 1}: ${pyRepr(token)} has ` +
              "a '.' in a file whose decimal point is ',' (1,25 for 1.25): a '.' can only separate groups of three digits " +
              "(16.384,5); save the file with one decimal point");
          }
        }
      }
      for (const c of line) if (c !== 46) out[k++] = c === 44 ? 46 : c;
    } else {
      out.set(line, k);
      k += line.length;
    }
    out[k++] = 10;
    start = end + 1;
  }
  return out.subarray(0, k);
}

export function skippedSummary(t) {
  const parts = [];
  const n = t.skipped.length;
  if (n) {
    const shown = t.skipped.slice(0, 5).join(", ") + (n > 5 ? ", ..." : "");
    const named = [...t.labels.entries()].sort((a, c) => c[1] - a[1]).map(([l, c]) => `${c} ${l}:`).join(", ");
    let text = `skipped ${n} non-data line${n !== 1 ? "s" : ""} (${named ? named + " lines; " : ""}` +
      `line${n !== 1 ? "s" : ""} ${shown})`;
    if (t.cut.length) {
      const c = t.cut.length;
      const shownC = t.cut.slice(0, 5).join(", ") + (c > 5 ? ", ..." : "");
      text += `, ${c} of them data rows cut short (line${c !== 1 ? "s" : ""} ${shownC})`;
    }
    parts.push(text);
  }
  if (t.garbled.size) {
    const g = [...t.garbled.keys()].sort((a, c) => a - c);
    const why = [...new Set(t.garbled.values())].sort().join(", ");
    const shown = g.slice(0, 5).join(", ") + (g.length > 5 ? ", ..." : "");
    parts.push(`${g.length} damaged line${g.length !== 1 ? "s" : ""} skipped (${why}: line${g.length !== 1 ? "s" : ""} ${shown})`);
  }
  return parts.join("; ");
}

// ------------------------------------------------------------------------------------- names (names.py)

const UNIT_RE = /[\[(<{].*?[\])>}]/g;
const WORD_RE = /[A-Z]+(?![a-z])|[A-Z]?[a-z\u00b5]+|[0-9]+/g;
export const bare = (name) => name.replace(UNIT_RE, "").toLowerCase().replace(/[^0-9a-z\u00b5]/g, "");
export const words = (name) => (name.replace(UNIT_RE, " ").match(WORD_RE) || []).map((w) => w.toLowerCase());
const nameUnit = (name) => {
  const m = /[\[(<{]\s*([^\])>}]*?)\s*[\])>}]/.exec(name);
  return m ? m[1].toLowerCase() : null;
};

// ------------------------------------------------------------------------------------- columns (columns.py)

const SENSOR_AXES = {
  accel: ["a", "acc", "accel", "accl", "accelerometer", "acceleration", "imuacc", "rawacc", "rawa"],
  mag: ["m", "mag", "magn", "magnet", "magnetometer", "compass", "imumag", "rawmag", "rawm"],
  gyro: ["g", "w", "gyr", "gyro", "gyroscope", "imugyr", "imugyro", "rawgyr", "rawgyro", "rawg", "omega", "rate"],
};
const STEMS = [...new Set(Object.values(SENSOR_AXES).flat())].sort((a, c) => c.length - a.length);
const STEM_RE = new RegExp(`^(${STEMS.join("|")})([xyz])$`);
const STEM_SENSOR = {};
for (const [sensor, stems] of Object.entries(SENSOR_AXES)) for (const s of stems) STEM_SENSOR[s] = sensor;
const SENSOR_WORDS = {
  accel: ["a", "acc", "accel", "accl", "accelerometer", "acceleration", "imuacc", "rawacc"],
  mag: ["m", "mag", "magn", "magnet", "magnetic", "magnetometer", "compass", "imumag", "rawmag"],
  gyro: ["g", "w", "gyr", "gyro", "gyroscope", "omega", "angular", "imugyr", "imugyro", "rawgyr", "rawgyro"],
  other: ["orientation", "quat", "quaternion", "euler", "gravity", "pos", "position", "vel", "velocity",
    "heading", "attitude", "rotation", "rot", "q"],
};
const READINGS = ["mean", "avg", "average", "median", "raw", "uncal", "uncalibrated"];
const NOT_READINGS = ["true", "truth", "ref", "reference", "expected", "ideal", "target", "nominal", "std", "sd",
  "stdev", "stddev", "sigma", "spread", "dev", "deviation", "se", "sem", "var", "variance", "err",
  "error", "min", "max", "range", "cov", "covariance", "bias", "offset", "scale", "cal", "calibrated", "corrected", "comp",
  "compensated", "norm", "normalized", "unit", "noise", "uncertainty"];
const COUNTER_NAMES = ["sample", "samples", "index", "idx", "i", "n", "count", "counter", "frame", "seq",
  "id", "no", "nr", "row", "line"];
const SENSOR_NAMES = { accel: "accelerometer", mag: "magnetometer", gyro: "gyroscope", other: "orientation" };

function axisOf(name) {
  const ws = words(name);
  for (let k = ws.length - 1; k >= 0; k--) {
    const w = ws[k];
    if (w === "x" || w === "y" || w === "z") return [w, [...ws.slice(0, k), ...ws.slice(k + 1)], null];
    const m = STEM_RE.exec(w);
    if (m) return [m[2], [...ws.slice(0, k), m[1], ...ws.slice(k + 1)], STEM_SENSOR[m[1]]];
  }
  return null;
}

export function triples(names) {
  const groups = new Map(), stems = new Map();
  names.forEach((name, j) => {
    const found = axisOf(name);
    if (found === null) return;
    const [axis, rest, stemSensor] = found;
    const key = JSON.stringify(rest);
    if (!groups.has(key)) groups.set(key, { x: [], y: [], z: [], rest });
    groups.get(key)[axis].push(j);
    stems.set(key, stems.get(key) || stemSensor);
  });
  const out = [];
  for (const [key, g] of groups) {
    if (g.x.length === 1 && g.y.length === 1 && g.z.length === 1) {
      let sensor = stems.get(key);
      if (!sensor) {
        sensor = null;
        for (const [s, ws] of Object.entries(SENSOR_WORDS)) if (g.rest.some((w) => ws.includes(w))) { sensor = s; break; }
      }
      out.push({ indices: [g.x[0], g.y[0], g.z[0]], words: g.rest, sensor });
    }
  }
  return out.sort((a, c) => Math.min(...a.indices) - Math.min(...c.indices));
}

const rank = (t) => (t.words.some((w) => NOT_READINGS.includes(w)) ? 2 : t.words.some((w) => READINGS.includes(w)) ? 0 : 1);

function bestTriples(found, sensor) {
  const wanted = sensor === null ? ["accel", "mag"] : [sensor];
  const usable = found.filter((t) => rank(t) < 2 && (wanted.includes(t.sensor) || t.sensor === null));
  if (!usable.length) return [];
  const key = usable.map((t) => [t.sensor === null ? 1 : 0, rank(t)]);
  let top = key[0];
  for (const k of key) if (k[0] < top[0] || (k[0] === top[0] && k[1] < top[1])) top = k;
  return usable.filter((t, i) => key[i][0] === top[0] && key[i][1] === top[1]);
}

function timeName(name) {
  const UNIT_NAMES = { s: "s", sec: "s", secs: "s", second: "s", seconds: "s", ms: "ms", msec: "ms",
    millis: "ms", milliseconds: "ms", us: "us", "\u00b5s": "us", usec: "us", micros: "us",
    microseconds: "us", ns: "ns", nsec: "ns", nanos: "ns", nanoseconds: "ns" };
  const TIME_WORDS = ["t", "time", "timestamp", "stamp", "ts", "clock", "elapsed", "tick", "ticks"];
  const ws = words(name);
  if (!ws.length) return [false, null];
  const flat = bare(name);
  if (ws.length === 1 && UNIT_NAMES[ws[0]]) return [true, UNIT_NAMES[ws[0]]];
  for (const t of TIME_WORDS) for (const u of Object.keys(UNIT_NAMES)) if (flat === t + u) return [true, UNIT_NAMES[u]];
  if (TIME_WORDS.includes(ws[0]) || TIME_WORDS.includes(ws[ws.length - 1])) {
    let unit = UNIT_NAMES[nameUnit(name) || ""] || null;
    if (unit === null) for (const w of ws) if (UNIT_NAMES[w]) { unit = UNIT_NAMES[w]; break; }
    return [true, unit];
  }
  return [false, null];
}

function isCounterOrTime(name) {
  const ws = words(name);
  return COUNTER_NAMES.includes(bare(name)) || (ws.length > 0 && COUNTER_NAMES.includes(ws[ws.length - 1])) || timeName(name)[0];
}

function onlyIncreases(v) {
  if (v.length < 50) return false;
  for (let i = 1; i < v.length; i++) if (!(v[i] - v[i - 1] > 0)) return false;
  return true;
}

function magnitudes(t, indices) {
  const ms = [];
  for (let r = 0; r < t.rows; r++) {
    const v = indices.map((j) => t.values[r * t.ncols + j]);
    if (v.every(Number.isFinite)) ms.push(Math.hypot(...v));
  }
  if (!ms.length) return "no finite rows";
  const mean = ms.reduce((a, c) => a + c, 0) / ms.length;
  const sd = Math.sqrt(ms.reduce((a, c) => a + (c - mean) ** 2, 0) / ms.length);
  return `mean |reading| ${fmt(mean, ".4g")}` + (mean > 0 ? `, spread ${fmt(100 * sd / mean, ".2g")} %` : "");
}

function question(t, sensor, options, why) {
  const who = sensor !== null ? `the ${SENSOR_NAMES[sensor]}'s` : "the sensor's";
  const listed = options.map((o) => `${o.map((j) => t.columnLabel(j)).join(", ")} (${magnitudes(t, o)}): --columns ` +
    o.map((j) => (t.names !== null && !t.columnLabel(j).includes(",") ? t.columnLabel(j) : String(j))).join(",")).join("; ");
  const e = new InputFileError(`${t.source}: ${why}: which are ${who} x, y, z? ${listed}`);
  e.options = options;
  return e;
}

function byPosition(t, sensor) {
  const skip = new Set(t.numeric.filter((j) => (t.names !== null && isCounterOrTime(t.names[j])) || onlyIncreases(t.column(j))));
  const cols = t.numeric.filter((j) => !skip.has(j));
  if (cols.length < 3) {
    const found = t.numeric.map((j) => t.columnLabel(j)).join(", ");
    throw new InputFileError(`${t.source}: ${t.numeric.length} numeric column${t.numeric.length !== 1 ? "s" : ""} (${found})` +
      (skip.size ? ", of which " + [...skip].sort((a, c) => a - c).map((j) => t.columnLabel(j)).join(", ") + " count or time" : "") +
      "; 3 are needed (x, y, z)");
  }
  if (cols.length >= 6) {
    const named = t.names === null ? "no header row names them" : "the header does not name them as axes";
    const options = [];
    for (let k = 0; k < cols.length - 2; k += 3) options.push(cols.slice(k, k + 3));
    throw question(t, sensor, options, `${cols.length} numeric columns and ${named}`);
  }
  const indices = cols.slice(0, 3);
  return { indices, names: t.names === null ? null : indices.map((j) => t.names[j]), chosenBy: "position" };
}

function resolve(t, item) {
  if (t.names !== null) {
    const where = t.names.flatMap((n, i) => (n === item ? [i] : []));
    if (where.length > 1) {
      throw new InputFileError(`${t.source}: the column name ${pyRepr(item)} is ambiguous: the header has it ` +
        `${where.length} times (columns ${where.join(", ")}, 0-based); give indices`);
    }
    if (where.length === 1) return where[0];
    const folded = t.names.map((n) => n.toLowerCase());
    if (folded.filter((n) => n === item.toLowerCase()).length === 1) return folded.indexOf(item.toLowerCase());
    const bares = t.names.map(bare);
    if (bare(item) && bares.filter((n) => n === bare(item)).length === 1) return bares.indexOf(bare(item));
  }
  const index = /^\s*[-+]?\d+\s*$/.test(item) ? parseInt(item, 10) : null;
  if (index === null) {
    if (t.names === null) {
      throw new InputFileError(`${t.source}: no column named ${pyRepr(item)}: the file has no header row; use 0-based indices 0-${t.ncols - 1}`);
    }
    throw new InputFileError(`${t.source}: no column named ${pyRepr(item)}; available: ${t.names.join(", ")}`);
  }
  if (!(index >= 0 && index < t.ncols)) {
    throw new InputFileError(`${t.source}: column index ${index} is out of range: the file has ${t.ncols} ` +
      `column${t.ncols !== 1 ? "s" : ""} (indices 0-${t.ncols - 1})`);
  }
  return index;
}

// The three columns (columns.choose_columns): columns given (a "x,y,z" string), else by the header's names
// for the sensor, else by position.
export function chooseColumns(t, columns, sensor) {
  if (columns) {
    const items = columns.split(",").map((s) => s.trim());
    if (items.length !== 3 || items.some((s) => s === "")) {
      throw new InputFileError(`--columns: expected three column names or 0-based indices separated by commas, got ${pyRepr(columns)}`);
    }
    const indices = items.map((it) => resolve(t, it));
    if (new Set(indices).size !== 3) {
      throw new InputFileError(`${t.source}: --columns names the same column twice (${indices.map((j) => t.columnLabel(j)).join(", ")})`);
    }
    return { indices, names: t.names === null ? null : indices.map((j) => t.names[j]), chosenBy: "columns" };
  }
  if (t.names === null) return byPosition(t, sensor);
  const found = triples(t.names).filter((tr) => tr.indices.every((j) => t.numeric.includes(j)));
  const best = bestTriples(found, sensor);
  if (best.length === 1) return { indices: best[0].indices, names: best[0].indices.map((j) => t.names[j]), chosenBy: "names" };
  if (best.length > 1) throw question(t, sensor, best.map((b) => b.indices), `the header names ${best.length} triples of axes`);
  const others = found.filter((tr) => tr.sensor !== null && tr.sensor !== sensor && rank(tr) < 2);
  if (others.length && sensor !== null) {
    const listed = others.map((o) => `${SENSOR_NAMES[o.sensor]}: ${o.indices.map((j) => t.names[j]).join(", ")}`).join("; ");
    throw new InputFileError(`${t.source}: the header names no ${SENSOR_NAMES[sensor]} columns (${listed}): ` +
      "is --sensor right? --columns chooses columns whatever their names");
  }
  return byPosition(t, sensor);
}

export function describeColumns(t, c) {
  let text;
  if (c.names !== null) text = c.names.map((n, k) => `${n} (#${c.indices[k]})`).join(", ");
  else text = c.indices.join(", ") + " (0-based; the file has no header row)";
  const sorted = [...c.indices].sort((a, b) => a - b);
  if (c.chosenBy === "names" && c.indices.some((j, k) => j !== sorted[k])) text += ", put in x, y, z order by their names";
  const byPos = c.chosenBy === "position";
  const counters = t.numeric.filter((j) => byPos && j < Math.max(...c.indices) && !c.indices.includes(j) && onlyIncreases(t.column(j)));
  if (byPos && t.numeric.length > 3) {
    text += ` of ${t.numeric.length} numeric columns: the first three ${counters.length ? "that are not counters " : ""}by default, others with --columns`;
  }
  if (counters.length) {
    text += `; column${counters.length > 1 ? "s" : ""} ${counters.map((j) => t.columnLabel(j)).join(", ")} only increase` +
      `${counters.length === 1 ? "s" : ""}: a counter or time stamp, skipped`;
  }
  return text;
}

// ------------------------------------------------------------------------------------- the rate (timebase.py)

const RATE_RANGE = [0.5, 10000.0];
const TIME_UNITS = { s: 1.0, ms: 1e-3, us: 1e-6, ns: 1e-9 };

function duration(seconds) {
  if (seconds >= 1) return `${fmt(seconds, ".3g")} s`;
  if (seconds >= 1e-3) return `${fmt(1e3 * seconds, ".3g")} ms`;
  return `${fmt(1e6 * seconds, ".3g")} us`;
}

function median(a) {
  const s = Float64Array.from(a).sort();
  const n = s.length;
  return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2;
}

function percentile(a, q) {
  const s = Float64Array.from(a).sort();
  const pos = (s.length - 1) * q / 100;
  const lo = Math.floor(pos), hi = Math.ceil(pos);
  return s[lo] + (s[hi] - s[lo]) * (pos - lo);
}

function rangeWarning(rate, source, hint) {
  if (RATE_RANGE[0] <= rate && rate <= RATE_RANGE[1]) return [];
  return [`the rate ${fmt(rate, ".3g")} Hz from ${source} is outside what sensors log (${fmt(RATE_RANGE[0], "g")} Hz-${fmt(RATE_RANGE[1] / 1000, "g")} kHz): ${hint}`];
}

export function describeTiming(tm) {
  let text = `${fmt(tm.rate, ".4g")} Hz from ${tm.source}`;
  if (tm.unit) {
    const how = { name: "", epoch: " since the epoch", steps: " by the size of its steps" }[tm.unitFrom || "name"];
    let steps = "";
    if (tm.steps) {
      const [lo, hi] = tm.steps;
      steps = hi - lo <= 0.02 * hi ? `; steps ${duration(lo)}` : `; steps ${duration(lo)}-${duration(hi)}`;
    }
    text += ` (${tm.unit}${how}${steps})`;
  }
  return text;
}

function columnTiming(t, column) {
  const name = t.columnLabel(column);
  const v = t.column(column);
  if (v.length < 3 || !v.every(Number.isFinite)) return [null, []];
  const steps = v.slice(1).map((x, i) => x - v[i]);
  if (v[v.length - 1] <= v[0] || steps.filter((s) => s < 0).length > 0.01 * steps.length) {
    return [null, [`column ${name} is named as a time but does not increase: not used for the rate`]];
  }
  const k = Math.min(16, v.length - 1);
  const per = median(Array.from({ length: v.length - k }, (_, i) => (v[i + k] - v[i]) / k));
  if (!(per > 0)) return [null, [`the time stamps of column ${name} do not advance over ${k} readings: not used for the rate`]];
  let unit = timeName(name)[1];
  let unitFrom = "name";
  if (unit === null) {
    const t0 = Math.abs(v[0]);
    unit = Object.keys(TIME_UNITS).find((u) => 1e9 <= t0 * TIME_UNITS[u] && t0 * TIME_UNITS[u] <= 4.1e9 &&
      RATE_RANGE[0] <= 1.0 / (per * TIME_UNITS[u]) && 1.0 / (per * TIME_UNITS[u]) <= RATE_RANGE[1]) || null;
    unitFrom = "epoch";
  }
  if (unit === null) {
    const middle = 0.5 * (Math.log10(RATE_RANGE[0]) + Math.log10(RATE_RANGE[1]));
    let bestU = null, bestD = Infinity;
    for (const u of Object.keys(TIME_UNITS)) {
      const d = Math.abs(-Math.log10(per * TIME_UNITS[u]) - middle);
      if (d < bestD) { bestD = d; bestU = u; }
    }
    unit = bestU;
    unitFrom = "steps";
  }
  const scale = TIME_UNITS[unit];
  const lo = percentile(steps, 10) * scale, hi = percentile(steps, 90) * scale;
  const tm = { rate: 1.0 / (per * scale), source: `time column ${name}`, unit, unitFrom, step: per * scale, steps: [lo, hi] };
  let warnings = rangeWarning(tm.rate, tm.source, unitFrom === "name" ? "is the unit in its name right?" :
    `check the time column's unit (taken as ${unit} from its steps)`);
  if (hi - lo > 0.5 * tm.step) {
    warnings = warnings.concat([`the readings are unevenly spaced (time column ${name}: 10 % of the steps are below ` +
      `${duration(lo)}, 10 % above ${duration(hi)}): the rate ${fmt(tm.rate, ".4g")} Hz is the median over ${k} readings; --rate overrides it`]);
  }
  tm.warnings = warnings;
  return [tm, []];
}

const RATE_RE = /^(?:fs|f_s|sample[ _-]?rate|sampling[ _-]?rate|sampling[ _-]?frequency|rate|odr|data[ _-]?rate)(?:\s*\[hz\])?\s*[,;:=\s]\s*([0-9]*\.?[0-9]+)\s*(?:hz)?$/i;

function preambleTiming(t) {
  if (t.rows === 0) return null;
  for (const [k, text] of t.preamble) {
    const m = RATE_RE.exec(text);
    if (m) {
      const value = parseFloat(m[1]);
      if (value > 0 && Number.isFinite(value)) {
        const source = `line ${k} (${text})`;
        return { rate: value, source, warnings: rangeWarning(value, source, "give --rate") };
      }
    }
  }
  return null;
}

// ------------------------------------------------------------------------------------- the readings (io.py)

// A log's readings for the sensor: {data (Float64Array, 3 a row), n, columns, table, timing, warnings,
// describeColumns, describeReading, mapping}.
export function readReadings(core, label, bytes, columns, sensor) {
  const t = readTable(core, label, bytes);
  const c = chooseColumns(t, columns || null, sensor);
  const n = t.rows;
  const data = new Float64Array(n * 3);
  for (let r = 0; r < n; r++) {
    for (let k = 0; k < 3; k++) {
      const col = c.indices[k];
      const v = t.values[r * t.ncols + col];
      if (!Number.isFinite(v)) {
        const where = `${t.source}, line ${t.lineNumbers[r]}`;
        const fields = t.damaged.has(t.lineNumbers[r] - 1) ? t.damaged.get(t.lineNumbers[r] - 1)
          : t.layout === "columns" ? split(t.lineText(t.lineNumbers[r]), t.delimiter) : t.lineText(t.lineNumbers[r]).match(NUMBER_RE) || [];
        const pos = t.layout !== "columns" ? t.numeric.indexOf(col) : col;
        const text = pos < fields.length ? fields[pos] : "";
        if (text === "") throw new InputFileError(`${where}: empty field (column ${t.columnLabel(col)})`);
        if (!isNumber(text)) throw new InputFileError(`${where}: ${pyRepr(text)} is not a number (column ${t.columnLabel(col)})`);
        throw new InputFileError(`${where}: ${text} in column ${t.columnLabel(col)} (readings must be finite numbers)`);
      }
      data[r * 3 + k] = v;
    }
  }
  let timing = null;
  const notes = [];
  let tcol = null;
  if (t.names !== null) tcol = t.numeric.find((j) => timeName(t.names[j])[0]);
  if (tcol !== undefined && tcol !== null && !c.indices.includes(tcol)) {
    const [tm, problem] = columnTiming(t, tcol);
    timing = tm;
    notes.push(...problem);
  }
  if (timing === null) timing = preambleTiming(t);
  const warnings = notes.concat(timing ? timing.warnings || [] : []).map((w) => `${t.source}: ${w}`);
  const describeReading = () => {
    const parts = [`${t.rows} ` + (t.records ? `records (${t.records})` : "rows")];
    if (t.decimal === ",") parts.push("decimal comma");
    const s = skippedSummary(t);
    if (s) parts.push(s);
    if (timing) parts.push("rate " + describeTiming(timing));
    if (sensor === "accel" && t.names !== null) {
      const g = bestTriples(triples(t.names), "gyro");
      if (g.length === 1 && !g[0].indices.some((j) => c.indices.includes(j))) parts.push("gyro " + g[0].indices.map((j) => t.columnLabel(j)).join(", "));
    }
    return parts.join("; ");
  };
  return {
    data, n, columns: c, table: t, timing, warnings, rate: timing ? timing.rate : null,
    describeColumns: () => describeColumns(t, c), describeReading,
    mapping: { columns: c.indices.map((j, k) => ({ axis: "xyz"[k], index: j, name: c.names === null ? null : c.names[k] })), chosen_by: c.chosenBy },
  };
}
