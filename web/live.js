// The live path: lines as they arrive (Web Serial, or any ReadableStream of bytes) through the file
// reader's rules line by line (a port of python/trical/live.py's LineReader: the layout learned from the
// first 20 lines with numbers, then each line a data row when its C-scanned shape has the data rows' key),
// every reading into the C stream calibrator (src/stream.c), and the settle rule of
// `trical capture --until good` (python/trical/capture.py: the live calibration is good and the one made
// when three quarters as many readings had been seen differs from it by at most two of its standard
// errors in every entry, with the sphere covered: trical_stream_settled in C).
import { readTable, chooseColumns, decimalPoint, InputFileError, MOTIONCAL_UNITS } from "./reader.js";
import { fromCore } from "./result.js";
import { UNITS, plausibleField } from "./autopilot.js";

export const STREAM_CAPACITY = Math.floor((4096 - 512) / (3 * 4 + 3)); // python/trical/stream.py DEFAULT_CAPACITY
export const SETTLE_SHARE = 0.75;
export const SETTLE_SPACING = 1.01;
export const UPDATE_SECONDS = 0.25;

const LABEL_RE = /^[ \t]*([A-Za-z][A-Za-z0-9_]*)[ \t]*:(?=[ \t]*[-+.0-9])/;

export class LineReader {
  constructor(core, sensor, columns, label = "<serial>") {
    this.core = core; this.sensor = sensor; this.columns = columns || null; this.label = label;
    this.learn = 20; this.learnLimit = 200;
    this.pending = []; this.numericLines = 0; this.partial = [];
    this.table = null; this.chosen = null;
    this.lines = 0; this.skipped = 0; this.damaged = 0; this.readings = 0;
  }

  // Bytes as they came (Uint8Array): the readings of the lines they complete, as [x, y, z] arrays.
  // Lines end at LF, CR LF or CR (an empty line between CR and LF is blank, and skipped).
  feed(bytes) {
    const out = [];
    let start = 0;
    for (let i = 0; i < bytes.length; i++) {
      const b = bytes[i];
      if (b === 10 || b === 13) {
        const piece = bytes.subarray(start, i);
        const line = this.partial.length ? concat([...this.partial, piece]) : piece;
        this.partial = [];
        if (line.length) this.line(line, out);
        start = i + 1;
      }
    }
    if (start < bytes.length) this.partial.push(bytes.slice(start));
    return out;
  }

  line(bytes, out) {
    this.lines++;
    if (this.table === null) {
      this.pending.push(bytes.slice());
      if (/\d/.test(String.fromCharCode(...bytes.subarray(0, 4096)))) this.numericLines++;
      if (this.pending.length > this.learnLimit) { this.pending.shift(); this.skipped++; }
      if (this.numericLines >= this.learn) this.learnLayout(out);
      return;
    }
    this.row(bytes, out);
  }

  learnLayout(out) {
    const text = concat(this.pending.flatMap((l) => [l, new Uint8Array([10])]));
    let table, chosen;
    try {
      table = readTable(this.core, this.label, text);
      if (table.records !== null) {
        throw new InputFileError(`${this.label}: ROS echo records are read from a file: save the echo ` +
          "(rostopic echo TOPIC > FILE) and run 'trical calibrate FILE'");
      }
      chosen = chooseColumns(table, this.columns, this.sensor);
    } catch (e) {
      if (e.options || this.numericLines >= this.learnLimit) throw e;
      this.learn = Math.min(2 * this.learn, this.learnLimit);
      return;
    }
    this.table = table; this.chosen = chosen;
    this.skipped += table.skipped.length;
    this.damaged += table.garbled.size;
    for (let r = 0; r < table.rows; r++) {
      const y = chosen.indices.map((j) => table.values[r * table.ncols + j]);
      if (y.every(Number.isFinite)) { out.push(y); this.readings++; } else this.damaged++;
    }
    this.pending = [];
  }

  // python/trical/table.py Table.row_values, then the chosen columns.
  row(bytes, out) {
    const t = this.table;
    let text = "";
    for (const b of bytes) text += String.fromCharCode(b);
    if (!text.trim()) return;
    for (const b of bytes) if (b < 9 || (b > 13 && b < 27) || (b > 27 && b < 32) || b === 0x7f || b >= 0xfe) { this.damaged++; return; }
    if (t.decimal === ",") { // in the C locale, as the table's rows were: a '.' not between thousands is damage
      const c = decimalPoint(text);
      if (c === null) { this.damaged++; return; }
      text = c;
      bytes = Uint8Array.from(text, (ch) => ch.charCodeAt(0));
    }
    const scanned = this.core.scan(concat([bytes, new Uint8Array([10])]));
    const shape = scanned.shapes[0] || "";
    const m = LABEL_RE.exec(text);
    if (t.matchKeyOf(m ? m[1] : "", shape) !== t.key) { this.skipped++; return; }
    const values = t.rowValues(text);
    const y = this.chosen.indices.map((j) => values[j]);
    if (!y.every(Number.isFinite)) { this.damaged++; return; }
    this.readings++;
    out.push(y);
  }

  mapping() {
    const c = this.chosen;
    if (!c) return null;
    return { columns: c.indices.map((j, k) => ({ axis: "xyz"[k], index: j, name: c.names === null ? null : c.names[k] })), chosen_by: c.chosenBy };
  }
}

function concat(parts) {
  let n = 0;
  for (const p of parts) n += p.length;
  const out = new Uint8Array(n);
  let k = 0;
  for (const p of parts) { out.set(p, k); k += p.length; }
  return out;
}

// One capture: the reader, the stream, the latest calibration, the history of the settle rule.
export class Capture {
  constructor(core, sensor, columns, units) {
    this.core = core; this.sensor = sensor;
    this.units = units || null;
    this.range = this.units !== null && this.units in UNITS ? plausibleField(this.units, sensor) : [0, 0];
    this.reader = new LineReader(core, sensor, columns);
    core.streamInit(STREAM_CAPACITY);
    this.calibration = null; this.problem = null; this.history = []; this.addedSince = 0;
    this.raw = [];
    this.rawBytes = 0;
  }

  feed(bytes) {
    this.raw.push(bytes.slice());
    this.rawBytes += bytes.length;
    const ys = this.reader.feed(bytes);
    for (const y of ys) this.core.streamAdd(y);
    this.addedSince += ys.length;
    return ys.length;
  }

  rawLog() { return new Blob(this.raw, { type: "text/plain" }); }

  update() {
    if (this.addedSince === 0 && (this.calibration !== null || this.problem !== null)) return this.calibration;
    this.addedSince = 0;
    const count = this.core.streamCount();
    if (count < 20) {
      this.problem = `waiting for readings (${count} of 20)`;
      return this.calibration;
    }
    this.core.settings(this.sensor, null, { canonical: 0, model: this.core.names.models.indexOf("auto"),
      field_min: this.range[0], field_max: this.range[1] });
    const [r, slot] = this.core.streamCalibrate();
    if (slot < 0) {
      this.calibration = null;
      this.problem = `calibration failed: ${r.status_text}`;
      return null;
    }
    // MotionCal's lines say their unit (Raw: 0.1 uT and 1/8192 g; Uni: uT and m/s^2): the input unit unless
    // one was given (capture.py motioncal_unit)
    const kind = this.reader.table && this.reader.table.motioncal;
    const unit = this.units || (kind ? MOTIONCAL_UNITS[kind][this.sensor] : "input units");
    this.calibration = fromCore(this.core, r, { sensor: this.sensor, field: 1.0, inputUnit: unit, outputUnit: "field",
      inputColumns: this.reader.mapping(), elapsed: null });
    this.calibration.slot = slot;
    this.problem = null;
    this.remember(this.core.streamSeen(), this.calibration);
    return this.calibration;
  }

  remember(seen, cal) {
    const h = this.history;
    h.push([seen, cal]);
    if (h.length >= 3 && h[h.length - 2][0] < SETTLE_SPACING * h[h.length - 3][0]) h.splice(h.length - 2, 1);
    let last = -1;
    h.forEach(([n], i) => { if (n <= SETTLE_SHARE * seen) last = i; });
    if (last > 0) h.splice(0, last);
  }

  settled() {
    const cal = this.calibration;
    if (cal === null || cal.verdict !== "good" || !this.history.length) return false;
    const seen = this.history[this.history.length - 1][0];
    const earlier = this.history.filter(([n]) => n <= SETTLE_SHARE * seen).map(([, c]) => c);
    return earlier.length > 0 && this.core.streamSettled(earlier[earlier.length - 1].slot, cal.slot, 2.0);
  }

  // The held readings calibrated into unit directions (for the view), and each one's coverage cell.
  directions() {
    const cal = this.calibration;
    const y = this.core.streamReadings();
    const out = [];
    if (!cal) return out;
    const M = cal.matrix, b = cal.offset;
    for (let k = 0; k < y.length; k += 3) {
      const d = [y[k] - b[0], y[k + 1] - b[1], y[k + 2] - b[2]];
      const u = [0, 1, 2].map((i) => M[i][0] * d[0] + M[i][1] * d[1] + M[i][2] * d[2]);
      const n = Math.hypot(u[0], u[1], u[2]);
      if (n > 0) out.push([u[0] / n, u[1] / n, u[2] / n]);
    }
    return out;
  }
}

export { InputFileError };
