// Autopilot parameter files and MotionCal's packet from a calibration: a port of python/trical/autopilot.py
// (ardupilot_export, px4_export with the options --orientation, --instance, --device-id, --lossy; not
// --params, the vehicle's parameter file, nor --input-unit), paramfiles.py (the parm, qgc and shell
// layouts, --system-id) and send.py (packet), pinned by tests/web against `trical export --format F` and
// `trical send`'s packet.
import { fmt, lineText, pyRepr } from "./pyfmt.js";

export const STANDARD_GRAVITY = 9.80665;
const UNIT_SCALE = {
  mG: { uT: 10.0, mG: 1.0, gauss: 1000.0, nT: 0.01, "0.1 uT": 1.0 },
  gauss: { uT: 0.01, mG: 0.001, gauss: 1.0, nT: 1e-5, "0.1 uT": 0.001 },
  uT: { uT: 1.0, mG: 0.1, gauss: 100.0, nT: 0.001, "0.1 uT": 0.1 },
  "m/s^2": { "m/s^2": 1.0, g: STANDARD_GRAVITY, "1/8192 g": STANDARD_GRAVITY / 8192.0 },
};
const MAV_REAL32 = 9, MAV_INT32 = 6;
const ARDUPILOT_OFFSETS_MAX = 1800.0;
const ARDUPILOT_FIELD_RANGE = [185.0, 875.0];
const PX4_THRESHOLDS = { "mag offset": [0.005, 0.01], "mag scale": [0.01, 0.01], "mag offdiagonal": [0.01, 0.01],
  "accel offset": [0.01, 0.01], "accel scale": [0.01, 0.01] };
export const FORMATS = { ardupilot: ["ardupilot", "parm"], "ardupilot-qgc": ["ardupilot", "qgc"],
  px4: ["px4", "shell"], "px4-qgc": ["px4", "qgc"] };

// python/trical/units.py
export const UNITS = { counts: [null, 0.0, 0.0], g: ["accel", 0.85, 1.15], "m/s^2": ["accel", 0.85 * 9.80665, 1.15 * 9.80665],
  uT: ["mag", 15.0, 90.0], mG: ["mag", 150.0, 900.0], gauss: ["mag", 0.15, 0.9], nT: ["mag", 15000.0, 90000.0] };

export class ExportError extends Error {}
// --strict: a warning refuses the export
export class StrictError extends ExportError {}
// an option's value the export cannot take (the CLI's exit 2): message, the option's name before it
export class OptionError extends ExportError {
  constructor(option, message) { super(option ? `${option}: ${message}` : message); }
}

// ArduPilot's enum Rotation (libraries/AP_Math/rotations.h): number -> name (without ROTATION_)
export const ROTATIONS = ["NONE", "YAW_45", "YAW_90", "YAW_135", "YAW_180", "YAW_225", "YAW_270", "YAW_315", "ROLL_180",
  "ROLL_180_YAW_45", "ROLL_180_YAW_90", "ROLL_180_YAW_135", "PITCH_180", "ROLL_180_YAW_225", "ROLL_180_YAW_270",
  "ROLL_180_YAW_315", "ROLL_90", "ROLL_90_YAW_45", "ROLL_90_YAW_90", "ROLL_90_YAW_135", "ROLL_270", "ROLL_270_YAW_45",
  "ROLL_270_YAW_90", "ROLL_270_YAW_135", "PITCH_90", "PITCH_270", "PITCH_180_YAW_90", "PITCH_180_YAW_270",
  "ROLL_90_PITCH_90", "ROLL_180_PITCH_90", "ROLL_270_PITCH_90", "ROLL_90_PITCH_180", "ROLL_270_PITCH_180",
  "ROLL_90_PITCH_270", "ROLL_180_PITCH_270", "ROLL_270_PITCH_270", "ROLL_90_PITCH_180_YAW_90", "ROLL_90_YAW_270",
  "ROLL_90_PITCH_68_YAW_293", "PITCH_315", "ROLL_90_PITCH_315", "PITCH_7", "ROLL_45", "ROLL_315"];
const CUSTOM_ROTATIONS = { 100: "CUSTOM_OLD", 101: "CUSTOM_1", 102: "CUSTOM_2" };

// R = Rz(yaw) Ry(pitch) Rx(roll) of rotation number (Vector3::rotate); entries below 1e-15 made 0.
function rotationMatrix(number) {
  const deg = { ROLL: 0, PITCH: 0, YAW: 0 };
  if (number === 38) Object.assign(deg, { ROLL: 90, PITCH: 68.8, YAW: 293.3 }); // "actually" these (rotations.h)
  else for (const [, axis, d] of ROTATIONS[number].matchAll(/(ROLL|PITCH|YAW)_(\d+)/g)) deg[axis] = Number(d);
  const rad = (d) => d * (Math.PI / 180); // numpy's radians: d * (pi / 180)
  const [cr, sr, cp, sp, cy, sy] = [Math.cos(rad(deg.ROLL)), Math.sin(rad(deg.ROLL)), Math.cos(rad(deg.PITCH)),
    Math.sin(rad(deg.PITCH)), Math.cos(rad(deg.YAW)), Math.sin(rad(deg.YAW))];
  const rx = [[1, 0, 0], [0, cr, -sr], [0, sr, cr]], ry = [[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]], rz = [[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]];
  return matmul(matmul(rz, ry), rx).map((r) => r.map((v) => (Math.abs(v) < 1e-15 ? 0 : v)));
}

// [number, name, matrix] of a rotation given by number ("2") or name ("YAW_90", "ROTATION_YAW_90", "Yaw90").
export function rotation(spec) {
  const text = String(spec).trim();
  let number = null;
  if (/^[0-9]+$/.test(text)) number = Number(text);
  else {
    const key = text.toUpperCase().replace(/^ROTATION_/, "").replace(/[^A-Z0-9]/g, "");
    ROTATIONS.forEach((name, n) => { if (name.replaceAll("_", "") === key) number = n; });
    for (const [n, name] of Object.entries(CUSTOM_ROTATIONS)) if (name.replaceAll("_", "") === key) number = Number(n);
  }
  if (number !== null && number in CUSTOM_ROTATIONS) {
    throw new OptionError("--orientation", `orientation ${text}: ArduPilot's custom rotation (${CUSTOM_ROTATIONS[number]}, the angles in ` +
      "COMPASS_CUS_ROLL/PIT/YAW or AHRS_CUSTOM_*) is not supported: give one of the named rotations (trical export --help lists them)");
  }
  if (number === null || !(number < ROTATIONS.length)) {
    throw new OptionError("--orientation", `orientation ${pyRepr(text)} is not one of ArduPilot's rotations (0-43 or a name such as ` +
      "NONE, YAW_90, ROLL_180, PITCH_270, ROLL_90_YAW_90: libraries/AP_Math/rotations.h)");
  }
  return [number, ROTATIONS[number], rotationMatrix(number)];
}


function implausibleField(value, unit, sensor) {
  if (value == null || !(unit in UNITS)) return null;
  const [kind, lo, hi] = UNITS[unit];
  if (kind !== sensor || (lo <= value && value <= hi)) return null;
  return `${fmt(value, ".4g")} ${unit}, outside the ${fmt(lo, "g")}-${fmt(hi, "g")} ${unit} plausible for a raw sensor`;
}

// (field_min, field_max) of --units for a sensor (units.plausible_field); an Error for the other sensor's unit.
export function plausibleField(units, sensor) {
  const [kind, lo, hi] = UNITS[units];
  if (kind !== null && kind !== sensor) {
    throw new ExportError(`units '${units}' are a ${kind === "mag" ? "magnetometer" : "accelerometer"}'s, ` +
      `not a${sensor === "accel" ? "n accelerometer" : " magnetometer"}'s`);
  }
  return [lo, hi];
}

function unitScale(cal, target) {
  const table = UNIT_SCALE[target];
  const unit = cal.input_unit;
  if (!(unit in table)) {
    throw new ExportError(`the readings' unit is '${unit}': the board applies these values to readings in ` +
      `${target}, so the unit must be one of ${Object.keys(table).join(", ")} (give it with --input-unit, or ` +
      "calibrate with --units)");
  }
  const why = implausibleField(table[unit] * cal.field_magnitude, target, cal.sensor);
  if (why !== null) {
    throw new ExportError(`the fitted field is ${fmt(cal.field_magnitude, ".4g")} ${unit} (${why}): the readings are not in ${unit}, ` +
      `and the board would apply these offsets to readings in ${target}; calibrate with the readings' true unit (--units)`);
  }
  return table[unit];
}

function symmetricMatrix(cal, who) {
  const m = cal.matrix;
  const big = Math.max(...m.flat().map(Math.abs));
  for (let i = 0; i < 3; i++) for (let j = 0; j < 3; j++) {
    if (Math.abs(m[i][j] - m[j][i]) > 1e-12 * big) {
      throw new ExportError(`${who} takes a symmetric matrix and this calibration's is ${cal.canonical}: calibrate with --canonical symmetric`);
    }
  }
  return m.map((r, i) => r.map((v, j) => 0.5 * (v + m[j][i])));
}

// ---------------------------------------------------------------- small linear algebra (3x3)

const matmul = (a, b) => a.map((r) => [0, 1, 2].map((j) => r[0] * b[0][j] + r[1] * b[1][j] + r[2] * b[2][j]));
const sub = (a, b) => a.map((r, i) => r.map((v, j) => v - b[i][j]));
function inv(m) {
  const [a, b, c] = m[0], [d, e, f] = m[1], [g, h, i] = m[2];
  const A = e * i - f * h, B = -(d * i - f * g), C = d * h - e * g;
  const det = a * A + b * B + c * C;
  return [[A / det, -(b * i - c * h) / det, (b * f - c * e) / det],
    [B / det, (a * i - c * g) / det, -(a * f - c * d) / det],
    [C / det, -(a * h - b * g) / det, (a * e - b * d) / det]];
}
// sigma_max of a 3x3 matrix: the square root of the largest eigenvalue of A^T A (closed form)
function norm2(a) {
  const t = a[0].map((_, j) => a.map((r) => r[j]));
  const s = matmul(t, a);
  const p1 = s[0][1] ** 2 + s[0][2] ** 2 + s[1][2] ** 2;
  const q = (s[0][0] + s[1][1] + s[2][2]) / 3;
  if (p1 === 0) return Math.sqrt(Math.max(s[0][0], s[1][1], s[2][2]));
  const p2 = (s[0][0] - q) ** 2 + (s[1][1] - q) ** 2 + (s[2][2] - q) ** 2 + 2 * p1;
  const p = Math.sqrt(p2 / 6);
  const B = s.map((r, i) => r.map((v, j) => (v - (i === j ? q : 0)) / p));
  const detB = B[0][0] * (B[1][1] * B[2][2] - B[1][2] * B[2][1]) - B[0][1] * (B[1][0] * B[2][2] - B[1][2] * B[2][0]) +
    B[0][2] * (B[1][0] * B[2][1] - B[1][1] * B[2][0]);
  const r = Math.min(1, Math.max(-1, detB / 2));
  const phi = Math.acos(r) / 3;
  return Math.sqrt(Math.max(0, q + 2 * p * Math.cos(phi)));
}
const vnorm = (v) => Math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
const diagm = (d) => [[d[0], 0, 0], [0, d[1], 0], [0, 0, d[2]]];

// [the diagonal of an accelerometer's M, the loss stated when lossy dropped the rest, or null]
function diagonalAccel(cal, who, params, lossy) {
  const m = cal.matrix;
  const d = [m[0][0], m[1][1], m[2][2]];
  if (!m.some((r, i) => r.some((v, j) => i !== j && v !== 0))) return [d, null];
  const worst = norm2(matmul(sub(diagm(d), m), inv(m)));
  if (!lossy) {
    throw new ExportError(`${who} has no off-diagonal accelerometer terms (${params} is one scale per axis) and ` +
      `this calibration's cross-coupling changes a reading by up to ${fmt(100 * worst, ".3g")} %: ` +
      "calibrate with --model diagonal, or export with --lossy to drop it");
  }
  return [d, `the off-diagonal terms of M were dropped: the corrected reading is off by up to ${fmt(100 * worst, ".3g")} % ` +
    "of its magnitude (sigma_max((D - M) M^-1))"];
}

const P = (name, value) => ({ name, value, type: MAV_REAL32 });

// ---------------------------------------------------------------- ArduPilot

function ardupilotNames(sensor, instance) {
  const k = instance === 0 ? "" : String(instance + 1);
  if (sensor === "mag") {
    return { offset: [..."XYZ"].map((a) => `COMPASS_OFS${k}_${a}`), diagonal: [..."XYZ"].map((a) => `COMPASS_DIA${k}_${a}`),
      offdiagonal: [..."XYZ"].map((a) => `COMPASS_ODI${k}_${a}`), scale: `COMPASS_SCALE${k}` };
  }
  return { offset: [..."XYZ"].map((a) => `INS_ACC${k}OFFS_${a}`), scale: [..."XYZ"].map((a) => `INS_ACC${k}SCAL_${a}`) };
}

// ArduPilot's parameters; opts: {orientation (number or name), instance (0-2), lossy}.
export function ardupilotExport(cal, opts = {}) {
  const instance = opts.instance == null ? 0 : opts.instance;
  if (!(Number.isInteger(instance) && instance >= 0 && instance <= 2)) throw new OptionError("--instance", `ArduPilot has compasses and accelerometers 0-2, not ${instance}`);
  const names = ardupilotNames(cal.sensor, instance);
  const k = instance === 0 ? "" : String(instance + 1);
  const notes = [], warnings = [];
  if (cal.sensor === "accel") {
    if (opts.orientation != null) {
      rotation(opts.orientation);
      notes.push("ArduPilot applies AHRS_ORIENTATION after INS_ACCOFFS/INS_ACCSCAL (in the sensor's frame): " +
        "the orientation does not change them");
    }
    const c = unitScale(cal, "m/s^2");
    const [diag, loss] = diagonalAccel(cal, "ArduPilot", "INS_ACCSCAL", opts.lossy);
    const ofs = cal.offset.map((v) => c * v);
    const scale = diag.map((v) => STANDARD_GRAVITY * v / c);
    "XYZ".split("").forEach((a, i) => {
      const o = ofs[i], s = scale[i];
      if (Math.abs(o) > STANDARD_GRAVITY || !(s >= 0.8 && s <= 1.2)) {
        warnings.push(`INS_ACC axis ${a}: offset ${fmt(o, ".4g")} m/s^2, scale ${fmt(s, ".4g")}: outside what ArduPilot's own ` +
          "accelerometer calibration accepts (|offset| <= 9.80665 m/s^2, scale 0.8-1.2; " +
          "AccelCalibrator::accept_result): check the unit and the sensor");
      }
    });
    notes.push(`ArduPilot applies INS_ACC* to the accelerometer whose id is INS_ACC${k}_ID: load them onto the vehicle the readings came from, the IMU unchanged`);
    return { autopilot: "ardupilot", sensor: "accel",
      params: names.offset.map((n, i) => P(n, ofs[i])).concat(names.scale.map((n, i) => P(n, scale[i]))),
      applies: "acc = (raw_m/s^2 - INS_ACCOFFS) .* INS_ACCSCAL (per axis), then AHRS_ORIENTATION", notes, warnings, loss };
  }
  const c = unitScale(cal, "mG");
  let r = [[1, 0, 0], [0, 1, 0], [0, 0, 1]];
  if (opts.orientation == null) {
    notes.push("no --orientation or --params: the compass is assumed mounted unrotated (COMPASS_ORIENT or " +
      "AHRS_ORIENTATION 0, NONE); for a rotated one ArduPilot applies these values in its " +
      "rotated frame: export with --orientation NAME|NUMBER or --params FILE");
  } else {
    const [number, name, m] = rotation(opts.orientation);
    r = m;
    notes.push(`rotated into the frame ArduPilot applies them in: ${name} (${number}, from --orientation); b' = R b, M' = R M R^T`);
  }
  const rt = r[0].map((_, j) => r.map((row) => row[j]));
  const rf = cal.field_magnitude;
  let mat = matmul(matmul(r, symmetricMatrix(cal, "ArduPilot")), rt).map((row) => row.map((v) => rf * v));
  mat = mat.map((row, i) => row.map((v, j) => 0.5 * (v + mat[j][i])));
  const rb = r.map((row) => row[0] * cal.offset[0] + row[1] * cal.offset[1] + row[2] * cal.offset[2]);
  const ofs = rb.map((v) => -c * v);
  const length = vnorm(ofs);
  if (length > ARDUPILOT_OFFSETS_MAX) {
    warnings.push(`|COMPASS_OFS| is ${fmt(length, ".0f")} mG, above COMPASS_OFFS_MAX ${fmt(ARDUPILOT_OFFSETS_MAX, ".0f")} mG: ArduPilot's pre-arm ` +
      "check refuses to arm (\"Compass offsets too high\", AP_Arming::compass_checks); move the " +
      "compass away from iron and currents, or raise COMPASS_OFFS_MAX if the offset is real");
  }
  const fld = c * rf;
  const [lo, hi] = ARDUPILOT_FIELD_RANGE;
  if (!(lo <= fld && fld <= hi)) {
    warnings.push(`the corrected field is ${fmt(fld, ".0f")} mG, outside ${fmt(lo, ".0f")}-${fmt(hi, ".0f")} mG: ArduPilot's pre-arm check ` +
      "refuses to arm (\"Check mag field\", AP_Arming::compass_checks)");
  }
  notes.push(`ArduPilot applies COMPASS_OFS${k}_* to the compass whose id is COMPASS_DEV_ID${k}: load them onto the vehicle the readings ` +
    "came from, compass order unchanged; motor compensation (COMPASS_MOT*) is not touched");
  const params = names.offset.map((n, i) => P(n, ofs[i]))
    .concat(names.diagonal.map((n, i) => P(n, mat[i][i])))
    .concat([P(names.offdiagonal[0], mat[0][1]), P(names.offdiagonal[1], mat[0][2]), P(names.offdiagonal[2], mat[1][2]), P(names.scale, 1.0)]);
  return { autopilot: "ardupilot", sensor: "mag", params,
    applies: "mag = mat * (R raw_mG + COMPASS_OFS), mat = [[DIA_X ODI_X ODI_Y] [ODI_X DIA_Y ODI_Z] [ODI_Y ODI_Z DIA_Z]]",
    notes, warnings, loss: null };
}

// ---------------------------------------------------------------- PX4

function px4Threshold(what, nw, held, lost, names, heldIs) {
  const [recent, older] = PX4_THRESHOLDS[what];
  const change = vnorm(nw.map((v, i) => v - held[i]));
  if (change > Math.max(recent, older) || lost < 1e-6) return null;
  const who = change <= Math.min(recent, older) ? "PX4" : "PX4 releases before the 0.005 gauss threshold";
  const limit = who === "PX4" ? Math.min(recent, older) : Math.max(recent, older);
  return `${names} differ from ${heldIs} by ${fmt(change, ".3g")} (vector length), at most ${fmt(limit, "g")}: ${who} keeps ` +
    `${heldIs} (${what} setter, src/lib/sensor_calibration), and the corrected reading is off by up to ` +
    `${fmt(100 * lost, ".2g")} % of the field`;
}

// A PX4 device id as the INT32 parameter holds it (ids above 2^31 are stored negative).
function deviceId(n) {
  if (!(Number.isInteger(n) && n >= -(2 ** 31) && n < 2 ** 32)) throw new OptionError("--device-id", `a device id is a 32-bit number, not ${n}`);
  return n >= 2 ** 31 ? n - 2 ** 32 : n;
}

// PX4's parameters; opts: {instance (0-3), deviceId, lossy}.
export function px4Export(cal, opts = {}) {
  const instance = opts.instance == null ? 0 : opts.instance;
  if (!(Number.isInteger(instance) && instance >= 0 && instance <= 3)) throw new OptionError("--instance", `PX4 has calibration slots 0-3 (CAL_MAG0..3), not ${instance}`);
  const kind = cal.sensor === "mag" ? "MAG" : "ACC";
  const p = `CAL_${kind}${instance}_`;
  const notes = [], warnings = [];
  const params = [];
  if (opts.deviceId != null) {
    const id = deviceId(opts.deviceId);
    params.push({ name: `${p}ID`, value: id, type: MAV_INT32 });
    notes.push(`${p}ID ${id} (from --device-id): PX4 applies CAL_${kind}${instance}_* to the sensor with this device id`);
  } else {
    notes.push(`${p}ID is not written: PX4 applies these values only to the sensor whose device id equals it ` +
      "(else preflight says the sensor is uncalibrated). Read it in the MAVLink console (QGroundControl: " +
      `Analyze Tools > MAVLink Console) with 'param show ${p}ID' (0: never calibrated; then ` +
      `'listener sensor_${kind === "MAG" ? "mag" : "accel"}' shows the device_id), and export again ` +
      "with --device-id N, or --params FILE of the vehicle's saved parameters");
  }
  const heldIs = "PX4's defaults (what it holds after a boot)";
  const b = cal.offset;
  let checks, applies, diag, loss = null;
  if (cal.sensor === "mag") {
    const c = unitScale(cal, "gauss");
    const rf = cal.field_magnitude;
    const s = symmetricMatrix(cal, "PX4").map((r) => r.map((v) => rf * v));
    const off = b.map((v) => c * v);
    diag = [s[0][0], s[1][1], s[2][2]];
    const odiag = [s[0][1], s[0][2], s[1][2]];
    [..."XYZ"].forEach((a, i) => params.push(P(`${p}${a}OFF`, off[i])));
    [..."XYZ"].forEach((a, i) => params.push(P(`${p}${a}SCALE`, diag[i])));
    [..."XYZ"].forEach((a, i) => params.push(P(`${p}${a}ODIAG`, odiag[i])));
    const sInv = inv(s);
    const soff = s.map((r) => (r[0] * off[0] + r[1] * off[1] + r[2] * off[2]) / c);
    checks = [["mag offset", off, [0, 0, 0], vnorm(soff) / rf, `${p}X/Y/ZOFF (gauss)`]];
    const hd = [1, 1, 1], ho = [0, 0, 0];
    const withScale = sub(s, diagm(diag)).map((r, i) => r.map((v, j) => v + (i === j ? hd[i] : 0)));
    const withOdiag = [[diag[0], ho[0], ho[1]], [ho[0], diag[1], ho[2]], [ho[1], ho[2], diag[2]]];
    checks.push(["mag scale", diag, hd, norm2(matmul(sub(withScale, s), sInv)), `${p}X/Y/ZSCALE`]);
    checks.push(["mag offdiagonal", odiag, ho, norm2(matmul(sub(withOdiag, s), sInv)), `${p}X/Y/ZODIAG`]);
    applies = "mag = S * (raw_gauss - OFF), S = [[XSCALE XODIAG YODIAG] [XODIAG YSCALE ZODIAG] " +
      "[YODIAG ZODIAG ZSCALE]], then CAL_MAG_ROT / board rotation";
  } else {
    const c = unitScale(cal, "m/s^2");
    [diag, loss] = diagonalAccel(cal, "PX4", `${p}*SCALE`, opts.lossy);
    const off = b.map((v) => c * v);
    const scale = diag.map((v) => STANDARD_GRAVITY * v / c);
    [..."XYZ"].forEach((a, i) => params.push(P(`${p}${a}OFF`, off[i])));
    [..."XYZ"].forEach((a, i) => params.push(P(`${p}${a}SCALE`, scale[i])));
    const ho = [0, 0, 0], hs = [1, 1, 1];
    checks = [["accel offset", off, ho, Math.max(...scale.map((s, i) => Math.abs(s * (off[i] - ho[i])))) / STANDARD_GRAVITY, `${p}X/Y/ZOFF (m/s^2)`],
      ["accel scale", scale, hs, Math.max(...scale.map((s, i) => Math.abs(hs[i] / s - 1))), `${p}X/Y/ZSCALE`]];
    applies = "acc = (raw_m/s^2 - OFF) .* SCALE (per axis), then the rotation";
  }
  for (const [what, nw, old, lost, names] of checks) {
    const w = px4Threshold(what, nw, old, lost, names, heldIs);
    if (w !== null) warnings.push(w);
  }
  notes.push(`instance ${instance}: the parameters are CAL_${kind}${instance}_* (--instance 0-3 chooses the slot; PX4 ` +
    `finds the slot whose CAL_${kind}n_ID is the sensor's)`);
  return { autopilot: "px4", sensor: cal.sensor, params, applies, notes, warnings, loss };
}

// ---------------------------------------------------------------- the files (paramfiles.py)

const FLOAT32_MAX = 3.4028234663852886e38;
function valueText(p) {
  if (p.type === MAV_INT32) return String(p.value);
  if (!(Math.abs(p.value) <= FLOAT32_MAX)) {
    throw new ExportError(`${p.name} would be ${fmt(p.value, ".9g")}, beyond the autopilot's float32 parameters: the ` +
      "calibration's matrix or offset is not a sensor's");
  }
  return fmt(Math.fround(p.value), ".9g");
}

const comment = (text) => "# " + lineText(text).replaceAll("NOTE:", "note:");

// The file `trical export SOURCE --format F` writes (F one of FORMATS) and the export (its notes, warnings,
// loss); opts: ardupilotExport's and px4Export's, and systemId (the *-qgc formats' vehicle, 1-255).
export function exportFile(cal, format, source, opts = {}) {
  const [pilot, layout] = FORMATS[format];
  const systemId = opts.systemId == null ? 1 : opts.systemId;
  if (pilot === "px4" && opts.orientation != null) {
    throw new OptionError(null, `--orientation is not for --format ${format} (PX4 applies its rotation after the calibration, so it does not change CAL_MAG0_*)`);
  }
  if (pilot === "ardupilot" && opts.deviceId != null) {
    throw new OptionError(null, `--device-id is not for --format ${format} (ArduPilot sets COMPASS_DEV_ID itself)`);
  }
  if (systemId !== 1 && layout !== "qgc") throw new OptionError(null, `--system-id is for the QGroundControl formats (*-qgc), not --format ${format}`);
  if (!(Number.isInteger(systemId) && systemId >= 1 && systemId <= 255)) throw new OptionError("--system-id", `${systemId} is not in the range 1<=x<=255`);
  const exp = pilot === "ardupilot" ? ardupilotExport(cal, opts) : px4Export(cal, opts);
  const head = [`trical ${cal.trical_version || ""} ${cal.sensor} calibration`.replace("  ", " ") +
    (source ? ` from ${source}` : "") + `, verdict ${cal.verdict || "not recorded"}, readings in ${cal.input_unit}`];
  const comments = head.map(comment);
  comments.push(comment(`${exp.autopilot === "ardupilot" ? "ArduPilot" : "PX4"} applies: ${exp.applies}`));
  if (exp.loss) comments.push(comment(`LOSSY: ${exp.loss}`));
  for (const n of exp.notes) comments.push(comment(`note: ${n}`));
  for (const w of exp.warnings) comments.push(comment(`WARNING: ${w}`));
  let lines;
  if (layout === "parm") lines = comments.concat(exp.params.map((p) => `${p.name},${valueText(p)}`));
  else if (layout === "shell") lines = comments.concat(exp.params.map((p) => `param set ${p.name} ${valueText(p)}`));
  else {
    lines = [`# Onboard parameters for Vehicle ${systemId}`, "#", `# Stack: ${pilot === "ardupilot" ? "ArduPilot" : "PX4 Pro"}`]
      .concat(comments, ["#", "# Vehicle-Id Component-Id Name Value Type"], exp.params.map((p) => `${systemId}\t1\t${p.name}\t${valueText(p)}\t${p.type}`));
  }
  if (opts.strict && exp.warnings.length) {
    throw new StrictError(`not exported (--strict): ${exp.warnings[0].split(/\s+/).filter(Boolean).join(" ")}` +
      (exp.warnings.length > 1 ? ` (and ${exp.warnings.length - 1} more)` : ""));
  }
  return [lines.join("\n") + "\n", exp];
}

// ---------------------------------------------------------------- MotionCal's packet (send.py)

export function crc16(bytes, crc = 0xffff) {
  for (const b of bytes) {
    crc ^= b;
    for (let k = 0; k < 8; k++) crc = crc & 1 ? (crc >>> 1) ^ 0xa001 : crc >>> 1;
  }
  return crc & 0xffff;
}

// The 68 bytes `trical send PARAMS.json` writes for a magnetometer calibration (no --accel).
export function packet(cal) {
  if (cal.sensor !== "mag") {
    throw new ExportError("MotionCal's packet carries a magnetometer calibration (hard and soft iron): give the " +
      "magnetometer's PARAMS.json (an accelerometer's offsets go with --accel)");
  }
  const c = unitScale(cal, "uT");
  const rf = cal.field_magnitude;
  const s = symmetricMatrix(cal, "the packet").map((r) => r.map((v) => rf * v));
  const values = [0, 0, 0, 0, 0, 0, ...cal.offset.map((v) => c * v), c * rf, s[0][0], s[1][1], s[2][2], s[0][1], s[0][2], s[1][2]];
  const out = new Uint8Array(68);
  out[0] = 117; out[1] = 84;
  const dv = new DataView(out.buffer);
  values.forEach((v, i) => {
    const f = Math.fround(v);
    if (!Number.isFinite(f)) throw new ExportError("a value does not fit in a float (the packet's numbers are float32)");
    dv.setFloat32(2 + 4 * i, f, true);
  });
  dv.setUint16(66, crc16(out.subarray(0, 66)), true);
  return out;
}

// ---------------------------------------------------------------- the board's echo (send.py exchange)

const SOFTIRON_FROM_PACKET = [10, 13, 14, 13, 11, 15, 14, 15, 12];
const NAMES1 = ["accel zero-g x", "accel zero-g y", "accel zero-g z", "gyro zero-rate x", "gyro zero-rate y",
  "gyro zero-rate z", "hard iron x", "hard iron y", "hard iron z", "field"];
const NAMES2 = [0, 1, 2].flatMap((i) => [0, 1, 2].map((j) => `soft iron [${i}][${j}]`));
export const SAVE_FAILED = /couldn'?t save calibration/i;

// [kind, values, tolerances] of a Cal1:/Cal2: line (send.parse_echo), or null.
export function parseEcho(line) {
  const m = /(Cal1|Cal2):(.*)/.exec(line);
  if (!m) return null;
  const fields = m[2].split(",").map((f) => f.trim());
  if (fields.length !== (m[1] === "Cal1" ? 10 : 9)) return null;
  if (!fields.every((f) => /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/.test(f))) return null;
  const values = fields.map(Number);
  const tol = fields.map((f, i) => 10 ** -(f.includes(".") ? f.split(".")[1].length : 0) + 1e-6 * Math.abs(values[i]));
  return [m[1], values, tol];
}

// null when an echo agrees with the packet, else what differs (send.board_echo).
export function boardEcho(pkt, kind, values, tol) {
  const dv = new DataView(pkt.buffer, pkt.byteOffset);
  const f = Array.from({ length: 16 }, (_, i) => dv.getFloat32(2 + 4 * i, true));
  const expected = kind === "Cal1" ? f.slice(0, 10) : SOFTIRON_FROM_PACKET.map((i) => f[i]);
  const k = values.findIndex((v, i) => Math.abs(v - expected[i]) > tol[i]);
  if (k < 0) return null;
  return `${kind} ${(kind === "Cal1" ? NAMES1 : NAMES2)[k]} is ${fmt(values[k], ".6g")}, sent ${fmt(expected[k], ".6g")}`;
}
