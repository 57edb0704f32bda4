// A calibration as the CLI makes and writes it, from the core's result: the settings `trical calibrate`
// passes (python/trical/cli/common.py, calibration.py), the Calibration (result.py from_core), the
// parameters file JSON v1 (persistence.py to_dict / to_json), the summary (cli/summary.py) and the
// C header (export.py). Ports, pinned by tests/web against the CLI's own output files.
import { fmt, repr, dumps, int, lineText } from "./pyfmt.js";
import { reasonsOf, gapWords, headingWords, DIP_SOURCES } from "./verdict.js";
import { UNITS, plausibleField } from "./autopilot.js";

export const SENSOR_NAMES = { accel: "accelerometer", mag: "magnetometer" };
const CANONICAL = ["symmetric", "upper_triangular"];
const INITIAL_ESTIMATES = { 0: "identity", 1: "ellipsoid", 2: "sphere" };
const METRIC_KEYS = ["samples", "magnitude_rms_before", "magnitude_rms_after", "condition_number", "singular_ratio",
  "growth_ratio", "direction_spread", "residual_kurtosis", "relative_se", "reading_se", "misfit_ratio", "planar_ratio",
  "motion", "unique_samples", "autocorrelation", "consistency", "noise", "motion_rms", "quantization", "clipping_bias"];
const COUNT_METRICS = ["samples", "unique_samples"];

// Python's round(): half to even.
export function pyRound(x) {
  const f = Math.floor(x), d = x - f;
  if (d > 0.5) return f + 1;
  if (d < 0.5) return f;
  return f % 2 === 0 ? f : f + 1;
}

// cli/common.py motion_window: readings per block of the motion measure (0.5 s at the log's rate; 50 without one).
export function motionWindow(rate, n, window = 0.5) {
  return rate == null ? 50 : Math.max(2, pyRound(Math.min(window * rate, n + 1)));
}

export class CalibrationError extends Error {
  constructor(message, exit, calibration) { super(message); this.exit = exit; this.calibration = calibration; }
}

const ROTATE = "rotate the sensor slowly through as many different directions as you can (ideally the whole sphere) and record again";

// calibration.py _far_words: the reading farthest from the rest (the message of TRICAL_ERROR_FAR_READINGS).
function farWords(data) {
  const n = data.length / 3;
  const med = (a) => { const s = Float64Array.from(a).sort(); return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2; };
  const center = [0, 1, 2].map((j) => med(Array.from({ length: n }, (_, k) => data[3 * k + j])));
  let scale = 0;
  for (let k = 0; k < n; k++) for (let j = 0; j < 3; j++) scale = Math.max(scale, Math.abs(data[3 * k + j] - center[j]));
  scale = scale || 1.0;
  const dist = Array.from({ length: n }, (_, k) => Math.hypot(...[0, 1, 2].map((j) => (data[3 * k + j] - center[j]) / scale)) * scale);
  let k = 0;
  dist.forEach((d, i) => { if (d > dist[k]) k = i; });
  const typical = med(dist);
  const ratio = typical > 0 ? `, ${fmt(dist[k] / typical, ".3g")} times the median reading's distance from the median` : "";
  return `reading ${k + 1} of ${n} is (${[0, 1, 2].map((j) => fmt(data[3 * k + j], ".6g")).join(", ")})${ratio}`;
}

// calibration.py _error_for_status: [refused (an InputError) or failed, the message] of a C status.
function statusMessage(core, r, n, data) {
  const S = core.names.status, st = r.status;
  if (st === S.too_few_samples) {
    const need = core.names.min_samples;
    return ["refused", `only ${n} reading(s) were given (exact repeats of the reading before count once); at least ${need} ` +
      `are needed (the smallest model's ${need} parameters): record more readings while rotating the sensor through different directions`];
  }
  if (st === S.nonfinite_input) return ["refused", "a reading is NaN or infinite: remove or repair such readings and try again"];
  if (st === S.out_of_range) {
    const e = core.names.range_exp, d = Math.trunc(e * 0.30103);
    return ["refused", `the readings' largest value is beyond 2^${e} or below 2^-${e} units (about 1e${d} and 1e-${d}): their calibration ` +
      "would not be representable; give the readings in other units (a unit mix-up, or a wrong column?)"];
  }
  if (st === S.far_readings) {
    return ["refused", "a few readings lie so far from the rest (spikes, corrupted lines) that the others look flat and no " +
      `sphere fits them: ${farWords(data)}; remove such readings (or repair the lines) and calibrate again`];
  }
  if (st === S.degenerate_input) return ["refused", "the readings lie in a plane or on a line (a sphere fit is undetermined): " + ROTATE];
  if (st === S.not_ellipsoid) {
    return ["failed", "the algebraic fit of these readings is not an ellipsoid (too little orientation coverage, " +
      `or outliers): ${ROTATE}, or use method 'gn', which does not need the fit to be an ellipsoid`];
  }
  if (st === S.singular) {
    return ["failed", "a matrix became singular during the solve (the readings determine the calibration poorly): " + `${ROTATE}, or try another method`];
  }
  if (st === S.numerical) {
    return ["failed", "the solver produced a non-finite value: check the readings for extreme values " +
      "(a wrong column, a unit mix-up) or try another method"];
  }
  return ["failed", `internal error in the C core (${r.status_text}, status ${st}): please report this as a bug`];
}

// trical.calibrate as `trical calibrate FILE --sensor S` runs it: {cal} or a CalibrationError (exit 2 or 3,
// the CLI's message). readings: the reader's; opts: {sensor, method, force}.
export function calibrateReadings(core, readings, opts) {
  const sensor = opts.sensor;
  const n = readings.n;
  if (n < core.names.min_samples) {
    throw new CalibrationError(`${readings.table.source}: ${n} reading${n !== 1 ? "s" : ""}; at least ${core.names.min_samples} are needed ` +
      "(the offset model's parameters; the full model needs 9), ideally hundreds from many orientations", 2);
  }
  const units = opts.units || null;
  let range = [0, 0];
  if (units !== null && units in UNITS) {
    try { range = plausibleField(units, sensor); } catch (e) { throw new CalibrationError(e.message, 2); }
  }
  core.settings(sensor, opts.method || null, {
    canonical: CANONICAL.indexOf(opts.canonical || "symmetric"), model: core.names.models.indexOf(opts.model || "auto"),
    field_min: range[0], field_max: range[1], motion_window: motionWindow(readings.rate, n),
    ...(opts.robust == null ? {} : { robust: opts.robust ? 1 : 0 }),
    ...(opts.headingDip == null ? {} : { heading_dip_deg: Math.abs(opts.headingDip) }),
    ...(opts.settings || {}),
  });
  const start = performance.now();
  const r = core.calibrate(readings.data);
  const elapsed = (performance.now() - start) / 1000;
  const t = readings.table;
  const note = ` (columns used: ${readings.columns.indices.map((j) => t.columnLabel(j)).join(", ")} of the numeric columns ` +
    `${t.numeric.map((j) => t.columnLabel(j)).join(", ")}; if these are not the sensor's x, y, z, choose them with --columns)`;
  const method = opts.method || core.names.methods[core.names.default_method[sensor]];
  if (r.status === core.names.status.invalid_settings && opts.robust === true && !core.names.robust_methods.includes(method)) {
    // a combination of options, not a value out of range: the caller's usage (exit 2)
    throw new CalibrationError(`robust estimation is not available for method '${method}': use method ` +
      core.names.robust_methods.map((m) => `'${m}'`).join(", ") + " with robust", 2);
  }
  if (r.status !== core.names.status.ok && r.status !== core.names.status.refused) {
    const [kind, msg] = statusMessage(core, r, n, readings.data);
    throw new CalibrationError(`calibration ${kind === "refused" ? "refused" : "failed"}: ${msg}${note}`, 3);
  }
  const cal = fromCore(core, r, { sensor, field: 1.0, inputUnit: units || "input units", outputUnit: "field", inputColumns: readings.mapping, elapsed });
  if (cal.verdict === "refused" && !opts.force) {
    const msg = "calibration refused: " + cal.reasons.filter((x) => x.refuses).map((x) => x.message).join("; ");
    throw new CalibrationError(`${msg}${note} (--force writes it anyway)`, 3, cal);
  }
  return cal;
}

// result.py Calibration.from_core
export function fromCore(core, r, o) {
  const names = core.names;
  const used = {};
  for (const [k, v] of Object.entries(r.settings)) {
    if (k === "sensor" || k === "method" || k === "canonical") continue;
    used[k] = k === "model" ? names.models[v] : v;
  }
  const metrics = {};
  for (const k of METRIC_KEYS) metrics[k] = r[k];
  const cov = {
    fraction: r.coverage_fraction, cells: names.coverage_cells, cells_hit: r.coverage_cells_hit,
    gap_deg: r.coverage_gap_deg, gap_direction: r.coverage_gap_direction,
    missing: r.coverage_cells_hit >= names.coverage_cells ? null : gapWords(r),
  };
  let consistency = null;
  if (r.consistency_parts !== 0) {
    const parts = r.consistency_parts, part = r.consistency_part, n = r.samples;
    consistency = { parts, part, first_reading: Math.floor(part * n / parts), last_reading: Math.floor((part + 1) * n / parts) - 1,
      disagreement: r.consistency, offset: r.consistency_offset, gain: r.consistency_gain };
  }
  const source = DIP_SOURCES[r.heading_dip_source];
  const heading = source === "none" ? null : { rms_deg: r.heading_rms_deg, worst_deg: r.heading_worst_deg,
    calibration_deg: r.heading_calibration_deg, misfit_deg: r.heading_misfit_deg, dip_deg: r.heading_dip_deg, dip_source: source };
  return {
    sensor: o.sensor, method: names.methods[r.method], canonical: CANONICAL[r.canonical] || "symmetric",
    matrix: r.matrix, offset: r.offset, field: o.field, input_unit: o.inputUnit, output_unit: o.outputUnit,
    converged: !!r.converged, iterations: r.iterations, stop_reason: r.stop_reason_name, final_cost: r.final_cost,
    initial_estimate: INITIAL_ESTIMATES[r.initial_estimate] || "unknown", metrics, scale: r.scale, center: r.center,
    settings: used, elapsed_s: o.elapsed, trical_version: names.version, model: names.models[r.model],
    verdict: names.verdicts[r.verdict], reasons: reasonsOf(r, o.sensor, o.inputUnit, names),
    field_magnitude: r.field_magnitude, uncertainty_matrix: r.uncertainty_matrix, uncertainty_offset: r.uncertainty_offset,
    coverage: cov, rejected: r.rejected, robust: !!r.robust, consistency, heading, before_comparable: !!r.before_comparable,
    clipped: r.clipped, input_columns: o.inputColumns || null, settingKinds: names.setting_kinds, core: r,
  };
}

// ---------------------------------------------------------------- the parameters file (persistence.py)

const num = (x) => (Number.isFinite(x) ? x : null);

export function toDict(cal) {
  const metrics = { samples: null, magnitude_rms_before: null, magnitude_rms_after: null };
  for (const [k, v] of Object.entries(cal.metrics)) metrics[k] = COUNT_METRICS.includes(k) ? int(v) : num(v);
  const d = {
    format: "trical-calibration", version: int(1), sensor: cal.sensor, method: cal.method, canonical: cal.canonical,
    matrix: cal.matrix.map((row) => row.slice()), offset: cal.offset.slice(), field: cal.field,
    converged: cal.converged, iterations: int(cal.iterations), metrics, input_unit: cal.input_unit, output_unit: cal.output_unit,
  };
  if (cal.input_columns) {
    d.input = { columns: cal.input_columns.columns.map((c) => ({ axis: c.axis, index: int(c.index), name: c.name })),
      chosen_by: cal.input_columns.chosen_by };
  }
  d.model = cal.model;
  if (cal.verdict != null) d.verdict = cal.verdict;
  d.reasons = cal.reasons.map((x) => ({ code: x.code, message: x.message, refuses: x.refuses }));
  const c = cal.coverage;
  d.coverage = { fraction: c.fraction, cells: int(c.cells), cells_hit: int(c.cells_hit), gap_deg: c.gap_deg,
    gap_direction: c.gap_direction.slice(), missing: c.missing };
  d.uncertainty = { matrix: cal.uncertainty_matrix.map((row) => row.map(num)), offset: cal.uncertainty_offset.map(num) };
  d.field_magnitude = num(cal.field_magnitude);
  d.rejected = int(cal.rejected);
  d.clipped = int(cal.clipped);
  d.robust = cal.robust;
  d.before_comparable = cal.before_comparable;
  if (cal.consistency) {
    const s = cal.consistency;
    d.consistency = { parts: int(s.parts), part: int(s.part), first_reading: int(s.first_reading), last_reading: int(s.last_reading),
      disagreement: s.disagreement, offset: s.offset.map(num), gain: s.gain.map(num) };
  }
  if (cal.heading) {
    const h = cal.heading;
    d.heading = { rms_deg: num(h.rms_deg), worst_deg: num(h.worst_deg), calibration_deg: num(h.calibration_deg),
      misfit_deg: num(h.misfit_deg), dip_deg: num(h.dip_deg), dip_source: h.dip_source };
  }
  if (cal.stop_reason != null) d.stop_reason = cal.stop_reason;
  d.solver = { initial_estimate: cal.initial_estimate, final_cost: num(cal.final_cost), prescale_scale: num(cal.scale),
    prescale_center: cal.center.slice() };
  const settings = {};
  for (const [k, v] of Object.entries(cal.settings)) {
    settings[k] = typeof v === "string" ? v : cal.settingKinds[k] === 0 ? v : int(v);
  }
  d.settings = settings;
  if (cal.trical_version) d.trical_version = cal.trical_version;
  return d;
}

export function toJson(cal) {
  const d = toDict(cal);
  const lines = [];
  for (const [key, value] of Object.entries(d)) {
    if (key === "matrix") {
      lines.push(`  "matrix": [\n${value.map((row) => "    " + dumps(row)).join(",\n")}\n  ]`);
    } else {
      lines.push(`  ${dumps(key)}: ${dumps(value)}`);
    }
  }
  return "{\n" + lines.join(",\n") + "\n}\n";
}

// ---------------------------------------------------------------- the summary (cli/summary.py)

function unitLabels(cal) {
  const unitIn = cal.input_unit || "input units";
  let unitOut = cal.output_unit;
  if (!unitOut) unitOut = cal.field === 1.0 ? "field" : "output units";
  return [unitIn, unitOut];
}

function fieldText(cal) {
  const [, unitOut] = unitLabels(cal);
  if (unitOut === "field") return `field = ${fmt(cal.field, "g")} (output in units of the field)`;
  return `field = ${fmt(cal.field, "g")} ${unitOut}`;
}

function withSe(values, se, indent) {
  const texts = values.map((row, i) => row.map((v, j) => fmt(v, ".6g") + (se == null ? "" : ` +- ${fmt(se[i][j], ".2g")}`)));
  const width = Math.max(...texts.flat().map((t) => t.length));
  return texts.map((row) => indent + row.map((t) => t.padStart(width)).join("  "));
}

function fitLines(cal) {
  const m = cal.metrics;
  const lines = [];
  const n = m.samples || 0;
  const unique = m.unique_samples;
  const repeats = unique != null ? n - cal.rejected - unique : 0;
  if (repeats > 0.01 * n) {
    lines.push(`  repeats: ${repeats} readings repeat the one before exactly and count once (a logger faster than its sensor)`);
  }
  if (cal.robust) {
    lines.push(`  robust: ${cal.rejected} readings (${fmt(100 * cal.rejected / Math.max(n, 1), ".2g")} %) given weight 0; the calibration is the others'`);
  }
  const cons = cal.consistency;
  const rho = m.autocorrelation || 0;
  const corr = rho > 0 ? `; residuals correlated in time (lag 1: ${fmt(rho, ".2f")}), the standard errors widened ` +
    `${fmt(Math.sqrt((1 + rho) / (1 - rho)), ".2g")}x` : "";
  if (cons == null) lines.push("  time:   the parts of the log were not compared (too few readings, or no time order)" + corr);
  else if (cons.disagreement === 0) lines.push(`  time:   ${cons.parts} parts of the log in time order agree within their noise` + corr);
  else {
    lines.push(`  time:   readings ${cons.first_reading + 1}-${cons.last_reading + 1} fit a calibration of ` +
      `their own ${fmt(100 * cons.disagreement, ".2g")} % of the field better (of ${cons.parts} parts)` + corr);
  }
  if (cal.sensor === "accel" && (m.noise || 0) > 0) {
    lines.push(`  motion: |calibrated| varies ${fmt(100 * m.motion_rms, ".2g")} % of the field beyond its ` +
      `${fmt(100 * m.noise, ".2g")} % noise among readings of one direction (${fmt(m.motion, ".3g")}x the noise)`);
  }
  return lines;
}

// The summary `trical calibrate` prints; readings (optional) for its input and read lines.
export function formatSummary(cal, readings) {
  const [unitInMany, unitOut] = unitLabels(cal);
  const unitInOne = unitInMany === "input units" ? "input unit" : unitInMany;
  const fld = cal.field;
  const sensor = SENSOR_NAMES[cal.sensor] || cal.sensor;
  const m = cal.metrics;
  const n = m.samples;
  const lines = [`trical: ${sensor} (${cal.sensor}) calibration, method ${cal.method}, model ${cal.model}, ${n} readings`];
  if (readings) {
    lines.push(`  input:  ${readings.table.source}, columns ${readings.describeColumns()}`);
    lines.push(`  read:   ${readings.describeReading()}`);
  }
  lines.push(`  verdict: ${(cal.verdict || "unknown").toUpperCase()}` + (cal.reasons.length ? "" : " (no reason to doubt it)"));
  for (const x of cal.reasons) lines.push(`    - ${x.code}${x.refuses ? " (refuses)" : ""}: ${x.message}`);
  if (cal.model !== "full") {
    let why = { diagonal: "a scale per axis and the offset, no cross-coupling (any the sensor has stays in the output",
      offset: "the offset and one radius (the sensor's scale and cross-coupling errors stay in the output" }[cal.model];
    const auto = cal.settings && cal.settings.model === "auto";
    why += auto ? "; these readings cannot show them, and the magnitude error below is only in their directions)" +
      " (auto: the readings do not determine the larger models)" : ")";
    lines.push(`  model:  ${cal.model}: ${why}`);
  }
  lines.push(`  calibrated = field * M @ (raw - b), ${fieldText(cal)}`);
  lines.push(`  offset b [${unitInMany}], +- one standard error:`);
  lines.push(...withSe([cal.offset], [cal.uncertainty_offset], "    "));
  if (fld === 1.0) {
    lines.push(`  matrix M [${unitOut} per ${unitInOne}], ${cal.canonical}, +- one standard error:`);
    lines.push(...withSe(cal.matrix, cal.uncertainty_matrix, "    "));
  } else {
    lines.push(`  field * M [${unitOut} per ${unitInOne}], ${cal.canonical}, +- one standard error ` +
      "(the JSON's matrix is M, without the field):");
    lines.push(...withSe(cal.matrix.map((r) => r.map((v) => fld * v)), cal.uncertainty_matrix.map((r) => r.map((v) => fld * v)), "    "));
  }
  lines.push(`  fitted field magnitude: ${fmt(cal.field_magnitude, ".6g")} ${unitInMany} (mean semi-axis of the fitted ellipsoid)`);
  const cov = cal.coverage;
  lines.push(`  coverage: ${fmt(100 * cov.fraction, ".0f")} % of ${cov.cells} equal-area cells of the sphere; ${cov.missing || "every cell holds a reading"}`);
  lines.push(...fitLines(cal));
  if (cal.heading) {
    const lacks = cal.model === "full" ? "" : `; not counting the errors the ${cal.model} model lacks (above), which can be larger`;
    lines.push(`  heading: ${headingWords(cal.heading)}${lacks}`);
  }
  const before = 100.0 * m.magnitude_rms_before;
  const after = 100.0 * m.magnitude_rms_after;
  let ratio;
  if (cal.before_comparable === false) {
    ratio = " (before is not comparable: the offset is many times the field, so |raw| hardly varies as " +
      "the sensor turns; the verdict does not compare them)";
  } else if (after > 0 && before / after >= 1.05) ratio = `, ${fmt(before / after, ".3g")}x smaller`;
  else if (after > 0 && before / after > 0.95) ratio = ", about the same";
  else if (after > 0) ratio = `, WORSE: ${fmt(after / before, ".3g")}x larger`;
  else ratio = "";
  lines.push(`  magnitude error, RMS of |calibrated|/field - 1: before ${fmt(before, ".3g")} %, after ${fmt(after, ".3g")} %${ratio}`);
  lines.push(`  solver: ${cal.converged ? "converged" : "NOT converged"} after ${cal.iterations} iteration` +
    `${cal.iterations !== 1 ? "s" : ""} (stop: ${cal.stop_reason}); condition number of M ${fmt(m.condition_number, ".4g")}`);
  return lines.map(lineText).join("\n");
}

// ---------------------------------------------------------------- the C header (export.py)

const FLOAT_TINY = 1.1754943508222875e-38;

export function cFloat(x) {
  const f = Math.fround(x);
  if (!Number.isFinite(f)) throw new Error(`${repr(x)} does not fit in a C float`);
  let s = fmt(f, ".9g");
  if (!/[.eE]/.test(s)) s += ".0";
  return s + "f";
}

function row(values) {
  const largest = Math.max(0, ...values.map(Math.abs));
  return "{" + values.map((x) => {
    if (x !== 0 && Math.abs(x) < FLOAT_TINY) {
      if (Math.abs(x) > largest * 2 ** -24) throw new Error(`${repr(x)} is below the range of a C float (1.2e-38): give the readings in larger units`);
      x = 0.0;
    }
    return cFloat(x);
  }).join(", ") + "}";
}

const commentText = (s) => lineText(s).replaceAll("*/", "* /").replaceAll("/*", "/ *");

function inputText(cal, p) {
  if (!cal.input_columns) return "";
  const cols = cal.input_columns.columns;
  const which = cols.map((c, k) => `raw[${k}] = ${c.axis}: column ${c.name !== null ? commentText(c.name) + " " : ""}#${c.index}`).join(", ");
  const idx = cols.map((c) => c.index);
  const sorted = [...idx].sort((a, b) => a - b);
  const order = idx.every((v, k) => v === sorted[k]) ? "" : " (not the file's order: put in x, y, z order by their names)";
  return ` * Input: ${which} of the log${order};\n * the firmware passes its readings to ${p}_offset and ${p}_matrix in this order.\n`;
}

function outputUnit(cal) {
  let ou = commentText(cal.output_unit);
  if (ou === "field") ou = cal.field === 1.0 ? "units of the field (|out| = 1 on the sphere)" : "field units";
  return ou;
}

function description(cal, p) {
  const iu = commentText(cal.input_unit), ou = outputUnit(cal);
  const m = cal.metrics;
  let quality = ` * RMS of |calibrated| / field - 1: ${fmt(100 * m.magnitude_rms_before, ".3g")}% before, ` +
    `${fmt(100 * m.magnitude_rms_after, ".3g")}% after, over ${m.samples} readings\n`;
  if (cal.heading) quality += ` * expected tilt-compensated heading error: ${commentText(headingWords(cal.heading))}\n`;
  const iterations = `${cal.iterations} iteration${cal.iterations !== 1 ? "s" : ""}`;
  const stop = cal.stop_reason ? `, stopped by ${commentText(cal.stop_reason)}` : "";
  return ` * method: ${commentText(cal.method)} (${cal.converged ? "converged" : "NOT converged"}, ` +
    `${iterations}${stop}); matrix form: ${commentText(cal.canonical)}\n` +
    quality +
    " *\n" +
    ` * Units: raw readings and ${p}_offset in ${iu}; ${p}_matrix in 1/(${iu}),\n` +
    ` * so that |${p}_matrix (raw - ${p}_offset)| = 1 on the calibration sphere;\n` +
    ` * ${p}_field and the calibrated output in ${ou}.\n` +
    inputText(cal, p) +
    " *\n" +
    " * Apply:  out[i] = field * sum_j matrix[i][j] * (raw[j] - offset[j]), in C:\n" +
    ` *   for (int i = 0; i < 3; i++) out[i] = ${p}_field * (${p}_matrix[i][0] * (raw[0] - ${p}_offset[0])` +
    ` + ${p}_matrix[i][1] * (raw[1] - ${p}_offset[1]) + ${p}_matrix[i][2] * (raw[2] - ${p}_offset[2]));\n`;
}

function definitions(cal, p) {
  const iu = commentText(cal.input_unit), ou = outputUnit(cal);
  return `/* M, row-major, 1/(${iu}) */\n` +
    `static const float ${p}_matrix[3][3] = {\n` +
    cal.matrix.map((r) => "    " + row(r)).join(",\n") + "\n" +
    "};\n\n" +
    `/* b, ${iu} */\n` +
    `static const float ${p}_offset[3] = ${row(cal.offset)};\n\n` +
    `/* output magnitude, ${ou} */\n` +
    `static const float ${p}_field = ${cFloat(cal.field)};\n`;
}

export function cHeader(cal, prefix) {
  const p = prefix || `trical_${cal.sensor}`;
  if (!/^[A-Za-z_][A-Za-z0-9_]*$/.test(p)) throw new Error("the prefix must be a C identifier");
  const guard = p.toUpperCase() + "_H";
  const version = cal.trical_version ? ` ${commentText(cal.trical_version)}` : "";
  return "/*\n" +
    ` * ${p}.h: ${commentText(cal.sensor)} calibration generated by trical${version}.\n` +
    " *\n" +
    description(cal, p) +
    " */\n" +
    `#ifndef ${guard}\n` +
    `#define ${guard}\n\n` +
    definitions(cal, p) +
    "\n" +
    `#endif /* ${guard} */\n`;
}
