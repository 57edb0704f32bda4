// The page: a dropped (or chosen) log through the CLI's reader and calibration, its verdict, reasons,
// numbers and summary shown, its files downloadable; a board on Web Serial through the live path.
import { Core } from "./trical.js";
import { readReadings, InputFileError } from "./reader.js";
import { calibrateReadings, formatSummary, toJson, cHeader, CalibrationError } from "./result.js";
import { fmt } from "./pyfmt.js";
import { Capture, UPDATE_SECONDS } from "./live.js";
import { SphereView } from "./view.js";
import { exportFile, packet, parseEcho, boardEcho, SAVE_FAILED, ExportError, OptionError, StrictError } from "./autopilot.js";
import { turn, directionWords } from "./verdict.js";

const $ = (id) => document.getElementById(id);
const page = { core: null, calibration: null, readings: null, timing: null, capture: null, files: {} };
window.tricalPage = page;

function status(text) { $("status").textContent = text; }

function download(name, text, type = "text/plain") {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(text instanceof Blob ? text : new Blob([text], { type }));
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
}

// ------------------------------------------------------------------------------------ a file

// Read, calibrate and judge a file's bytes as `trical calibrate NAME --sensor S [--columns C] [--units U]`
// does, with the options of calibrateOptions(): {summary, json, header, error, exit}.
export function runBytes(name, bytes, sensor, columns, units, options = {}) {
  const core = page.core;
  const out = { summary: "", json: null, header: null, error: "", exit: 0, question: null };
  let readings;
  try {
    readings = readReadings(core, name, bytes, columns, sensor);
  } catch (e) {
    if (!(e instanceof InputFileError)) throw e;
    out.error = e.message; out.exit = 2; out.question = e.options || null;
    return out;
  }
  let cal;
  try {
    cal = calibrateReadings(core, readings, { ...options, sensor, units: units || null });
  } catch (e) {
    if (!(e instanceof CalibrationError)) throw e;
    out.error = e.message; out.exit = e.exit;
    if (e.calibration) { out.summary = formatSummary(e.calibration, readings); out.calibration = e.calibration; }
    return out;
  }
  out.calibration = cal;
  out.readings = readings;
  out.summary = formatSummary(cal, readings);
  out.json = toJson(cal);
  try { out.header = cHeader(cal, `trical_${sensor}`); } catch (e) { out.headerError = e.message; }
  out.warnings = readings.warnings;
  if (cal.verdict === "refused") { // --force: written, and still not a success
    out.exit = 3;
    out.error = "calibration refused (written anyway: --force): " + cal.reasons.filter((x) => x.refuses).map((x) => x.message).join("; ");
  }
  return out;
}
page.runBytes = runBytes;
page.exportFile = exportFile;
page.packet = packet;

const AXES = ["x", "y", "z"];

function showCalibration(cal, summary, ms) {
  $("result").hidden = false;
  $("verdict").textContent = cal.verdict.toUpperCase();
  $("verdict").className = "verdict-" + cal.verdict;
  $("timing").textContent = ms == null ? "" : `(${cal.metrics.samples} readings, shown ${fmt(ms, ".3g")} ms after the drop)`;
  const ul = $("reasons");
  ul.textContent = "";
  if (!cal.reasons.length) {
    const li = document.createElement("li");
    li.textContent = "no reason to doubt it";
    ul.appendChild(li);
  }
  for (const x of cal.reasons) {
    const li = document.createElement("li");
    li.dataset.code = x.code;
    li.innerHTML = "<code></code>: <span></span>";
    li.firstChild.textContent = x.code + (x.refuses ? " (refuses)" : "");
    li.lastChild.textContent = x.message;
    ul.appendChild(li);
  }
  const unitIn = cal.input_unit, unitOut = cal.output_unit;
  $("field-text").textContent = `field = ${fmt(cal.field, "g")} ${unitOut === "field" ? "(output in units of the field)" : unitOut}`;
  const body = $("numbers-body");
  body.textContent = "";
  const row = (label, values, se, unit, cls) => {
    const tr = document.createElement("tr");
    tr.className = cls;
    const th = document.createElement("th");
    th.scope = "row";
    th.textContent = label;
    tr.appendChild(th);
    values.forEach((v, j) => {
      const td = document.createElement("td");
      td.textContent = fmt(v, ".6g") + (se ? ` \u00b1 ${fmt(se[j], ".2g")}` : "");
      td.dataset.value = String(v);
      tr.appendChild(td);
    });
    const tu = document.createElement("td");
    tu.textContent = unit;
    tr.appendChild(tu);
    body.appendChild(tr);
  };
  cal.matrix.forEach((r, i) => row(`M row ${AXES[i]}`, r, cal.uncertainty_matrix[i], `${unitOut} per ${unitIn === "input units" ? "input unit" : unitIn}`, "matrix"));
  row("offset b", cal.offset, cal.uncertainty_offset, unitIn, "offset");
  $("summary").textContent = summary;
  $("prefix").placeholder = `trical_${cal.sensor}`;
}

// The calibration options as `trical calibrate`'s (--method, --model, --robust, --heading-dip,
// --canonical, --force); a dip out of its range throws.
function calibrateOptions() {
  const dip = $("heading-dip").value.trim();
  if ($("heading-dip").validity.badInput || (dip !== "" && !(Math.abs(Number(dip)) < 90))) {
    throw new Error(`--heading-dip: ${dip || "it"} is not a dip in degrees between -90 and 90`);
  }
  return {
    method: $("method").value || null, model: $("model").value, canonical: $("canonical").value, force: $("force").checked,
    robust: $("robust").value === "" ? null : $("robust").value === "on", headingDip: dip === "" ? null : Number(dip),
  };
}

// The export options as `trical export`'s (--orientation, --instance, --device-id, --system-id, --lossy,
// --strict); empty fields are options not given.
function exportOptions() {
  const int = (id, option) => {
    const el = $(id), text = el.value.trim();
    if (el.validity.badInput || (text !== "" && !Number.isInteger(Number(text)))) {
      const what = el.validity.badInput ? "it" : `'${text}'`;
      throw new OptionError(null, `Invalid value for '${option}': ${what} is not a valid integer.`);
    }
    return text === "" ? null : Number(text);
  };
  return { orientation: $("orientation").value.trim() || null, instance: int("instance", "--instance"),
    deviceId: int("device-id", "--device-id"), systemId: int("system-id", "--system-id"), lossy: $("lossy").checked,
    strict: $("strict").checked };
}

async function handleFile(file, started) {
  const sensor = $("sensor").value;
  const columns = $("columns").value.trim() || null;
  const bytes = new Uint8Array(await file.arrayBuffer());
  page.lastFile = { name: file.name, bytes };
  let options;
  try { options = calibrateOptions(); } catch (e) { status(`trical: error: ${e.message}`); page.done = (page.done || 0) + 1; return; }
  const out = runBytes(file.name, bytes, sensor, columns, $("units").value || null, options);
  page.last = out;
  $("question").hidden = true;
  if (out.calibration) {
    // a refused calibration is shown (the CLI prints its summary) and goes out only with --force
    page.calibration = out.calibration.verdict === "refused" && !options.force ? null : out.calibration;
    // the time from the drop to the result on screen: after the browser has laid it out
    showCalibration(out.calibration, out.summary, null);
    await new Promise((r) => requestAnimationFrame(() => setTimeout(r, 0)));
    page.timing = performance.now() - started;
    $("timing").textContent = `(${out.calibration.metrics.samples} readings, shown ${fmt(page.timing, ".3g")} ms after the drop)`;
  }
  if (out.error) {
    status(`trical: error: ${out.error}`);
    if (out.question) askColumns(out, "file");
  } else {
    status(`${file.name}: ${out.calibration.verdict}` + (out.warnings.length ? `; ${out.warnings.join("; ")}` : ""));
  }
  page.done = (page.done || 0) + 1;
}

// The CLI's question of ambiguous columns, with its choices; for: "file" (the answer calibrates the file
// again) or "live" (the answer is the columns of the next connection).
function askColumns(out, asker) {
  page.questionFor = asker;
  $("question").hidden = false;
  $("question-text").textContent = out.error;
  const sel = $("question-choice");
  sel.textContent = "";
  for (const o of out.question) {
    const opt = document.createElement("option");
    opt.value = o.join(",");
    opt.textContent = `columns ${o.join(", ")}`;
    sel.appendChild(opt);
  }
  sel.focus();
}

// ------------------------------------------------------------------------------------ live

async function connect() {
  if (!navigator.serial) {
    $("live-status").textContent = "This browser has no Web Serial (use Chromium, Chrome or Edge), or the page is not served from localhost or https.";
    return;
  }
  let port;
  try {
    port = await navigator.serial.requestPort();
  } catch (e) {
    $("live-status").textContent = `no port chosen (${e.message})`;
    return;
  }
  const baud = parseInt($("baud").value, 10);
  await port.open({ baudRate: baud });
  page.port = port;
  const sensor = $("sensor").value;
  let cap;
  try {
    cap = new Capture(page.core, sensor, $("columns").value.trim() || null, $("units").value || null);
  } catch (e) {
    $("live-status").textContent = `trical: error: ${e.message}`;
    try { await port.close(); } catch (e2) { /* closed */ }
    return;
  }
  page.capture = cap;
  $("connect").disabled = true; $("stop").disabled = false; $("raw-log").disabled = false;
  $("live-status").textContent = `connected at ${baud} baud; reading...`;
  const reader = port.readable.getReader();
  page.reader = reader;
  page.stopReason = null;
  let next = 0;
  try {
    for (;;) {
      const { value, done } = await reader.read();
      if (done) { page.stopReason = page.stopReason || "the board closed the port"; break; }
      if (value && value.length) {
        try { cap.feed(value); } catch (e) {
          page.stopReason = `trical: error: ${e.message}`;
          if (e.options) askColumns({ error: e.message, question: e.options }, "live"); // then connect again
          break;
        }
      }
      const now = performance.now();
      if (now >= next) {
        next = now + 1000 * UPDATE_SECONDS;
        liveUpdate(cap);
        if ($("until-good").checked && cap.settled()) {
          page.stopReason = "stopped: the verdict is good and the calibration has settled (--until good)";
          break;
        }
      }
    }
  } catch (e) {
    page.stopReason = page.stopReason || `disconnected (${e.message})`;
  }
  try { reader.releaseLock(); } catch (e) { /* already released */ }
  try { await port.close(); } catch (e) { /* closed */ }
  liveUpdate(cap);
  $("connect").disabled = false; $("stop").disabled = true;
  $("live-status").textContent = `${page.stopReason}; ${cap.core.streamSeen()} readings`;
  if (cap.calibration) {
    page.calibration = cap.calibration;
    showCalibration(cap.calibration, formatSummary(cap.calibration, null), null);
  }
}

// "Send to the board": MotionCal's packet written as `trical send` writes it, again every 2 s until the
// board's Cal1: and Cal2: lines after a packet agree with it to their printed precision (send.py exchange),
// for at most 10 s.
// The calibration the result buttons take, or null with the status saying why there is none.
function exportable() {
  if (!page.calibration) {
    status(page.last && page.last.calibration
      ? "trical: error: the calibration's verdict is refused: the readings do not support it; --force (Calibration options) keeps it"
      : "no calibration yet: drop a log or connect a board");
  }
  return page.calibration;
}

async function sendToBoard() {
  const out = $("send-status");
  if (!exportable()) return;
  let pkt;
  try { pkt = packet(page.calibration); } catch (e) { out.textContent = `trical: error: cannot send: ${e.message}`; return; }
  page.lastPacket = pkt;
  if (!navigator.serial) { out.textContent = "This browser has no Web Serial (use Chromium, Chrome or Edge)."; return; }
  let port;
  try { port = await navigator.serial.requestPort(); } catch (e) { out.textContent = `no port chosen (${e.message})`; return; }
  await port.open({ baudRate: parseInt($("baud").value, 10) });
  const writer = port.writable.getWriter();
  const reader = port.readable.getReader();
  const start = performance.now();
  let sends = 1, lastSend = start, pending = "", mismatch = null, echoes = 0;
  const confirmed = {};
  await writer.write(pkt);
  out.textContent = "sent the 68-byte packet; waiting for the board's Cal1:/Cal2: echo...";
  let result = null;
  let read = null;
  try {
    while (result === null) {
      const now = performance.now();
      if (now - start > 10000) {
        result = mismatch !== null
          ? `trical: error: the board did not store what was sent: ${mismatch} (in ${echoes} echo lines over 10 s, ${sends} packet${sends !== 1 ? "s" : ""} sent)`
          : `trical: error: no Cal1:/Cal2: answer within 10 s (${sends} packet${sends !== 1 ? "s" : ""} sent): is the board running ` +
            "a MotionCal calibration sketch (Adafruit_Sensor_Calibration's or PJRC's), at this baud rate?";
        break;
      }
      if (now - lastSend >= 2000 && Object.keys(confirmed).length < 2) {
        await writer.write(pkt);
        sends++; lastSend = now;
        for (const k of Object.keys(confirmed)) delete confirmed[k];
      }
      read = read || reader.read();
      const r = await Promise.race([read, new Promise((res) => setTimeout(() => res(null), 50))]);
      if (r === null) continue;
      read = null;
      if (r.done) { result = "trical: error: the port closed before the board answered"; break; }
      pending += new TextDecoder().decode(r.value);
      const lines = pending.split(/\r\n|\r|\n/);
      pending = lines.pop().slice(-4096);
      for (const line of lines) {
        if (SAVE_FAILED.test(line)) { result = `trical: error: the board could not save the calibration: '${line.trim().slice(0, 80)}'`; break; }
        const echo = parseEcho(line);
        if (echo === null) continue;
        echoes++;
        const why = boardEcho(pkt, ...echo);
        if (why === null) {
          confirmed[echo[0]] = line.trim();
          if (confirmed.Cal1 && confirmed.Cal2) {
            result = `stored: the board's echo agrees with what was sent (${sends} packet${sends !== 1 ? "s" : ""}, ` +
              `${fmt((performance.now() - start) / 1000, ".2g")} s): ${confirmed.Cal1} ${confirmed.Cal2}`;
            break;
          }
        } else {
          mismatch = why;
          delete confirmed[echo[0]];
        }
      }
    }
  } finally {
    try { await reader.cancel(); } catch (e) { /* closed */ }
    try { reader.releaseLock(); } catch (e) { /* released */ }
    try { writer.releaseLock(); } catch (e) { /* released */ }
    try { await port.close(); } catch (e) { /* closed */ }
  }
  out.textContent = result;
}

function liveUpdate(cap) {
  const cal = cap.update();
  const r = cap.reader;
  const seen = page.core.streamSeen();
  let words;
  if (cal) {
    page.view.set(cap.directions());
    const cov = cal.coverage;
    words = `coverage: ${fmt(100 * cov.fraction, ".0f")} % of ${cov.cells} equal-area cells; ${cov.missing ? cov.missing + ": " + turnWords(cal) : "every cell holds a reading"}`;
    $("live-status").textContent = `${seen} readings (${r.lines} lines, ${r.skipped} not data, ${r.damaged} damaged); ` +
      `verdict ${cal.verdict.toUpperCase()}${cal.reasons.length ? ": " + cal.reasons.map((x) => x.code).join(", ") : ""}; ` +
      `field ${fmt(cal.field_magnitude, ".6g")} ${cal.input_unit}`;
    showCalibration(cal, formatSummary(cal, null), null);
  } else {
    words = cap.problem || "waiting for readings";
  }
  $("coverage-words").textContent = words;
}

// What to do about the largest empty region (the words of the reason coverage, verdict.js).
function turnWords(cal) {
  return turn(cal.sensor, directionWords(cal.coverage.gap_direction));
}

// ------------------------------------------------------------------------------------ start

// One small calibration while the page loads (a made-up magnetometer turned through every direction),
// read and judged as a file is, shown nowhere: the browser then has the wasm's and the reader's hot code
// compiled by its optimising tier when the user's file comes.
function warmUp() {
  let text = "mx,my,mz\n";
  for (let k = 0; k < 12000; k++) {
    const z = 1 - 2 * (k + 0.5) / 12000, r = Math.sqrt(1 - z * z), a = k * 2.399963;
    text += `${(480 * r * Math.cos(a) + 30).toFixed(1)},${(450 * r * Math.sin(a) - 12).toFixed(1)},${(500 * z + 7).toFixed(1)}\n`;
  }
  const bytes = new TextEncoder().encode(text);
  for (let i = 0; i < 3; i++) runBytes("warm-up.csv", bytes, "mag", null);
}

async function main() {
  try {
    page.core = await Core.load();
  } catch (e) {
    status(`trical.wasm did not load (${e.message}): build it with web/build.sh`);
    return;
  }
  warmUp();
  status("ready: drop a log, choose one, or connect a board");
  page.view = new SphereView($("sphere"), page.core);
  $("serial-support").textContent = navigator.serial ? "Web Serial is available." :
    "This browser has no Web Serial: the live path needs Chromium, Chrome or Edge (files work everywhere).";
  const drop = $("drop");
  drop.addEventListener("dragover", (e) => { e.preventDefault(); drop.classList.add("over"); });
  drop.addEventListener("dragleave", () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    const started = performance.now();
    e.preventDefault();
    drop.classList.remove("over");
    const f = e.dataTransfer.files[0];
    if (f) handleFile(f, started);
  });
  $("file").addEventListener("change", (e) => {
    const f = e.target.files[0];
    if (f) handleFile(f, performance.now());
  });
  $("question-use").addEventListener("click", () => {
    $("columns").value = $("question-choice").value;
    if (page.questionFor === "live") {
      $("question").hidden = true;
      $("live-status").textContent = `columns ${$("columns").value} (--columns): connect the board again`;
      $("connect").focus();
    } else if (page.lastFile) handleFile(new File([page.lastFile.bytes], page.lastFile.name), performance.now());
  });
  $("save-json").addEventListener("click", () => exportable() && download("params.json", toJson(page.calibration), "application/json"));
  $("save-header").addEventListener("click", () => {
    if (!exportable()) return;
    const prefix = $("prefix").value.trim() || `trical_${page.calibration.sensor}`;
    try { download(`${prefix}.h`, cHeader(page.calibration, prefix), "text/x-c"); } catch (e) { status(`trical: error: --prefix: ${e.message}`); }
  });
  $("save-autopilot").addEventListener("click", () => {
    if (!exportable()) return;
    const format = $("autopilot").value;
    try {
      const [text, exp] = exportFile(page.calibration, format, "params.json", exportOptions());
      status([...exp.notes.map((n) => `note: ${n}`), ...(exp.loss ? [exp.loss] : []).concat(exp.warnings).map((w) => `warning: ${w}`)]
        .join(" | ") || `exported as ${format}`);
      download({ ardupilot: "compass.parm", "ardupilot-qgc": "ardupilot.params", px4: "px4.txt", "px4-qgc": "px4.params" }[format]
        .replace("compass", page.calibration.sensor === "mag" ? "compass" : "accel"), text);
    } catch (e) {
      if (!(e instanceof ExportError)) throw e;
      const where = e instanceof OptionError ? "" : e instanceof StrictError ? "params.json: " : `params.json: cannot export as ${format}: `;
      status(`trical: error: ${where}${e.message}`);
    }
  });
  $("send").addEventListener("click", sendToBoard);
  $("connect").addEventListener("click", connect);
  $("stop").addEventListener("click", async () => {
    page.stopReason = "stopped";
    try { await page.reader.cancel(); } catch (e) { /* done */ }
  });
  $("raw-log").addEventListener("click", () => page.capture && download("trical-capture.log", page.capture.rawLog()));
  page.ready = true;
}

main();
