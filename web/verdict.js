// Words for the verdict the C core reached: a port of python/trical/verdict.py (one message per
// reason, from the core's record: which test fired, the numbers it compared). No judgment is made
// here. Pinned to the Python by tests/web (the page's reasons equal the CLI's JSON on every
// recording of the corpus).
import { fmt } from "./pyfmt.js";

const AXES = ["x", "y", "z"];
export const DIP_SOURCES = { 0: "none", 1: "assumed", 2: "measured", 3: "model" };
const NANOTESLA_PER_UNIT = { uT: 1000.0, gauss: 100000.0, mG: 100.0, nT: 1.0 };

export function directionWords(v) {
  const order = [0, 1, 2].sort((a, b) => Math.abs(v[b]) - Math.abs(v[a]) || a - b);
  const main = order.filter((i) => Math.abs(v[i]) >= 0.45 * Math.abs(v[order[0]])).slice(0, 2);
  const words = main.map((i) => (v[i] >= 0 ? "+" : "-") + AXES[i]);
  return words.length === 1 ? words[0] : `between ${words[0]} and ${words[1]}`;
}

export function gapWords(r) {
  return `no readings within ${fmt(r.coverage_gap_deg, ".0f")} degrees of ${directionWords(r.coverage_gap_direction)}`;
}

export function headingWords(h) {
  let dip;
  if (h.dip_source === "measured") dip = `at the recording's dip of ${fmt(h.dip_deg, ".0f")} degrees`;
  else if (h.dip_source === "model") dip = `at the field model's dip of ${fmt(h.dip_deg, ".0f")} degrees at the place (--location)`;
  else dip = `at an assumed dip of ${fmt(h.dip_deg, ".0f")} degrees (setting heading_dip_deg; no accelerometer measured it)`;
  return `+-${fmt(h.rms_deg, ".2g")} degrees RMS, ${fmt(h.worst_deg, ".2g")} worst, ${dip}`;
}

export function turn(sensor, direction) {
  const what = !direction.startsWith("between") ? `its ${direction} axis` : `the direction ${direction}`;
  if (sensor === "accel") return `hold the device still with ${what} pointing up`;
  return `turn the device so that ${what} points along the magnetic field (north, and down in the northern hemisphere)`;
}

function robustHint(r, names, what) {
  if (r.settings.robust !== 0 || !["gn", "ml", "ellipsoid"].includes(names.methods[r.method])) return "";
  return `, or calibrate with robust estimation (--robust; robust=True in Python), which gives ${what} weight 0`;
}

function message(code, cause, value, limit, refuses, r, sensor, unit, names) {
  const model = names.models[r.model];
  const method = names.methods[r.method];
  if (code === "coverage") {
    if (cause === "spread" || cause === "gap_refuse") {
      const why = cause === "spread"
        ? `their spread is ${fmt(value, ".2g")}, below ${fmt(limit, ".2g")}: 0 is one direction, 1 a balanced sphere`
        : `no readings within ${fmt(value, ".0f")} degrees of the opposite side; beyond ${fmt(limit, ".0f")} degrees is refused`;
      return `the calibrated directions point (nearly) one way (${why}): rotate the device through as many ` +
        "different orientations as you can (ideally the whole sphere) and record again";
    }
    const ml = sensor === "accel" && method === "gn"
      ? "; for a continuous log, --method ml (method='ml') is the one to trust on part of the sphere: " +
        "gn's fit drifts there (README, \"Methods\")" : "";
    return `${gapWords(r)} (${fmt(100 * r.coverage_fraction, ".0f")} % of the sphere covered): ` +
      `${turn(sensor, directionWords(r.coverage_gap_direction))}, and record again${ml}`;
  }
  if (code === "planar") {
    const axis = directionWords(r.planar_normal).replace(/[+-]/g, "");
    const about = !axis.startsWith("between") ? `its ${axis} axis` : `an axis ${axis}`;
    const vehicle = sensor === "mag"
      ? "; a vehicle that cannot be tumbled calibrates with the yaw model: give each reading's up " +
        "direction and the field's dip (--up-columns or --level, with --location or --heading-dip; up= " +
        "and dip_deg= in Python)"
      : "";
    return `the directions lie near one plane: the device was turned only about ${about}; ` +
      `also tilt it (nose up and down, roll it on its side) and record again${vehicle}`;
  }
  if (code === "unchecked") {
    return `${fmt(value, ".0f")} readings for the ${model} model's ${fmt(limit, ".0f")} parameters: the fit is exact, and nothing ` +
      "redundant checks it (its standard errors rest on no residual); record more readings or poses to have it checked";
  }
  if (code === "undetermined") {
    const smaller = { full: " or choose a smaller model (--model diagonal or offset)",
      diagonal: " or choose the offset model (--model offset)" }[model] || "";
    if (cause === "misfit" && !refuses) {
      return `the ${model} model leaves ${fmt(value, ".3g")}x the full model's magnitude error (more than ` +
        `${fmt(limit, ".3g")}x): the sensor has errors this model lacks (cross-coupling, or a scale per axis), ` +
        "and they stay in the output; --model full (model='full') corrects them";
    }
    if (cause === "misfit") {
      return `the readings do not determine the full model, and the ${model} model leaves ${fmt(value, ".3g")}x its ` +
        `magnitude error (more than ${fmt(limit, ".3g")}x: the data need the parameters it lacks): record more orientations`;
    }
    if (cause === "few_readings") {
      return `only ${fmt(value, ".0f")} readings for the ${model} model's parameters (fewer than ${fmt(limit, ".0f")}, two a ` +
        "parameter): too few to check the fit against the noise (its standard errors rest on few residuals); record more readings";
    }
    if (cause === "poses") {
      return `${fmt(value, ".0f")} static poses for the ${model} model's ${fmt(limit, ".0f")} parameters: each pose fixes one ` +
        `constraint, so they cannot determine it whatever their noise; hold at least ${fmt(limit, ".0f")} ` +
        `different poses (twice as many checks them)${smaller}`;
    }
    if (cause === "relative_se" && !Number.isFinite(value)) {
      return `the readings do not determine the ${model} model (its normal equations are singular): record more orientations${smaller}`;
    }
    if (cause === "relative_se") {
      return `the readings do not determine the ${model} model: its largest standard error is ` +
        `${fmt(100 * value, ".2g")} % (of |M| for the matrix, of the field for the offset; above ${fmt(100 * limit, ".2g")} %): ` +
        `record more orientations${smaller}`;
    }
    return `the readings do not determine the ${model} model: its largest standard error is ${fmt(value, ".2g")} per ` +
      `reading (above ${fmt(limit, ".2g")}; pure noise gives about 1, the directions say too little): record more ` +
      `orientations${smaller}`;
  }
  if (code === "worse_than_raw" && cause === "residual_limit") {
    return `the magnitude error after calibration is ${fmt(100 * value, ".3g")} % of the field, above ${fmt(100 * limit, ".3g")} %: ` +
      "the readings do not lie on an ellipsoid (a sensor that did not turn, the wrong columns, motion, or " +
      "several sensors mixed); check the input and record again";
  }
  if (code === "worse_than_raw") {
    return `the magnitude error after calibration (${fmt(100 * value, ".3g")} %) is larger than before ` +
      `(${fmt(100 * limit, ".3g")} %): this calibration makes the readings worse; record again through many more orientations`;
  }
  if (code === "not_converged") {
    return `the solver stopped (${r.stop_reason_name}) after ${fmt(value, ".0f")} iterations ` +
      `(of at most ${fmt(limit, ".0f")}) without converging: the result may be poor; try --method gn or ml, or ` +
      "record more orientations";
  }
  if (code === "collapsed") {
    const moved = cause === "shrank"
      ? `smallest singular value shrank to ${fmt(value, ".2g")}x its start, below ${fmt(limit, ".2g")}x`
      : `largest singular value grew to ${fmt(value, ".2g")}x its start, above ${fmt(limit, ".2g")}x`;
    return `the solution collapsed toward a degenerate minimum (the matrix's ${moved}): ` +
      "the readings cover too few orientations, or gross outliers (zero rows, overflow values) pull the fit; " +
      "record again through many more" + robustHint(r, names, "outliers");
  }
  if (code === "field_implausible") {
    const lo = r.settings.field_min, hi = r.settings.field_max;
    return `the fitted field is ${fmt(value, ".4g")} ${unit}, ${cause === "field_low" ? "below" : "above"} the ` +
      `${fmt(lo, "g")}-${fmt(hi, "g")} ${unit} plausible in ${unit}: check --units (are the readings in another unit?)`;
  }
  if (code === "outliers") {
    const tails = cause === "kurtosis"
      ? `the residuals are heavy-tailed (kurtosis ${fmt(value, ".3g")}, above ${fmt(limit, ".3g")}; normal noise gives 3)` : "";
    if (r.rejected > 0) {
      const share = 100 * r.rejected / Math.max(r.samples, 1);
      const what = `the robust fit gave ${r.rejected} readings (${fmt(share, ".2g")} %) weight 0 and calibrated from the ` +
        "others" + (tails ? `; among those, ${tails}` : "");
      if (sensor === "accel") {
        return `${what}: some readings are disturbed (taken in motion, whose acceleration adds to gravity; ` +
          "a bump; a glitch): the calibration holds for the others; --static calibrates from the still " +
          "intervals, and rejected_mask() (Python) marks the readings left out";
      }
      return `${what}: some readings are disturbed (iron or a magnet nearby, a current switched on for a while, ` +
        "a glitch): the calibration holds for the others; rejected_mask() (Python) marks the readings left out";
    }
    return `${tails}: some readings are disturbed (iron or a magnet nearby, a bump during a pose); remove them ` +
      "or record again" + robustHint(r, names, "them");
  }
  if (code === "clipping" && cause === "pile") {
    return `${fmt(value, ".0f")} readings sit at an axis' extreme value (the ADC's rails or an overflow marker): use a ` +
      "larger measuring range, or remove those readings" + robustHint(r, names, "them");
  }
  if (code === "clipping") {
    const axis = ["+x", "-x", "+y", "-y", "+z", "-z"][r.clipping_axis];
    return `the readings near ${axis} stop short of the fitted ellipsoid by ${fmt(100 * value, ".2g")} % of the field on ` +
      `average (above ${fmt(100 * limit, ".2g")} %: an axis at its analog rail, or a compressing amplifier): use a ` +
      "larger measuring range, or remove those readings";
  }
  if (code === "motion") {
    return "the accelerometer moved while recording: among readings of the same direction its calibrated " +
      `magnitude varies by ${fmt(100 * r.motion_rms, ".2g")} % of the field beyond its noise ` +
      `(${fmt(value, ".3g")}x the ${fmt(100 * r.noise, ".2g")} % of its quietest block; limits ` +
      `${fmt(limit, "g")}x and ${fmt(100 * r.settings.motion_min, "g")} %), and readings ` +
      "taken in motion hold the motion's acceleration as well as gravity: calibrate from the still " +
      "intervals with --static ('trical poses' lists them), or trical.detect_static()";
  }
  if (code === "inconsistent") return inconsistent(refuses, r);
  if (code === "heading" && cause === "heading_unbounded") {
    return `the expected heading error is not estimated: auto fell back to the ${model} model, which leaves ` +
      "out the soft iron these readings cannot determine, and its error on a compass's heading is not " +
      "bounded by them; record more orientations for the full model";
  }
  if (code === "heading") {
    const source = DIP_SOURCES[r.heading_dip_source];
    const d = fmt(r.heading_dip_deg, ".0f");
    const dip = source === "assumed" ? `an assumed dip of ${d} degrees (--heading-dip; heading_dip_deg= in Python)`
      : source === "model" ? `the field model's dip of ${d} degrees at the place` : `the dip of ${d} degrees`;
    const head = `a tilt-compensated compass from this calibration is expected to be ${fmt(value, ".2g")} degrees off (RMS over ` +
      `attitudes, at ${dip}; above ${fmt(limit, ".2g")} degrees): `;
    if (cause === "heading_calibration") {
      return head + `${fmt(r.heading_calibration_deg, ".2g")} degrees of it come from what the readings leave ` +
        "undetermined; record more readings through more orientations";
    }
    return head + `${fmt(r.heading_misfit_deg, ".2g")} degrees of it are one reading's misfit (the sensor's noise, or a ` +
      "distortion the ellipsoid model lacks): average several readings per heading, or keep the sensor " +
      "away from iron and currents";
  }
  if (code === "field_mismatch") return fieldMismatch(cause, value, limit, r, unit);
  return code;
}

function inconsistent(refuses, r) {
  const parts = r.consistency_parts, part = r.consistency_part, n = r.samples;
  const first = Math.floor(part * n / parts) + 1, last = Math.floor((part + 1) * n / parts);
  const field = r.field_magnitude;
  const o = r.consistency_offset;
  const offset = Math.hypot(o[0], o[1], o[2]);
  const gain = Math.max(...r.consistency_gain.map(Math.abs));
  let change = field > 0 ? `an offset ${fmt(100 * offset / field, ".2g")} % of the field away` : "another offset";
  if (gain >= 0.005) change += ` and gains up to ${fmt(100 * gain, ".2g")} % apart`;
  const head = refuses ? "the log is not one sensor state: " : "";
  return `${head}readings ${first}-${last} (part ${part + 1} of ${parts}, in time order) want a calibration of their own: ` +
    `it fits them ${fmt(100 * r.consistency, ".2g")} % of the field better than the whole log's (beyond their noise), ` +
    `with ${change}: the sensor's state changed during the recording (a current switched on, iron or a magnet ` +
    "moved near it, a temperature drift, two recordings in one file); record again without the change, or " +
    "calibrate the readings of one state alone";
}

function fieldMismatch(cause, value, limit, r, unit) {
  const s = r.settings;
  if (cause === "dip") {
    const measured = s.dip_measured_deg, expected = s.dip_expected_deg;
    if (measured * expected < 0) {
      return `the field's dip measured with the accelerometer is ${fmt(measured, ".1f")} degrees, the field model's at ` +
        `the place ${fmt(expected, ".1f")}: the other sign, so a magnetometer axis is inverted (a left-handed ` +
        "mounting: check the signs of its axes) or the accelerometer reads -1 g up at rest, or the location is wrong";
    }
    return `the field's dip measured with the accelerometer is ${fmt(measured, ".1f")} degrees, the ` +
      `field model's at the place ${fmt(expected, ".1f")} (${fmt(value, "+.1f")} degrees, beyond ` +
      `+-${fmt(limit, ".2g")}): the field here is not the Earth's (iron or steel nearby, inside a building or a ` +
      "vehicle), or the accelerometer's or magnetometer's calibration is off; a compass here points by the " +
      "local field: calibrate and use it away from iron, or check both calibrations";
  }
  const expected = s.field_expected;
  const fitted = expected + value;
  const head = `the fitted field is ${fmt(fitted, ".4g")} ${unit}, the field model's at the place ${fmt(expected, ".4g")} ${unit} ` +
    `(${fmt(value, "+.3g")} ${unit}, beyond +-${fmt(limit, ".3g")} ${unit})`;
  const ratio = expected > 0 ? fitted / expected : 0.0;
  const per = NANOTESLA_PER_UNIT[unit];
  const likely = Object.entries(NANOTESLA_PER_UNIT).filter(([u, n]) => per !== undefined && ratio > 0 &&
    Math.abs(Math.log10(n * ratio / per)) < 0.15 && u !== unit).map(([u]) => u);
  if (likely.length) {
    return `${head}: ${fmt(ratio, ".3g")} times the expected: the readings are likely in ${likely[0]}, not ${unit} ` +
      `(--units ${likely[0]})`;
  }
  return `${head}: the field here is disturbed (iron or steel nearby, inside a building or a vehicle), or the ` +
    "sensor's gain is far from its datasheet; the calibration corrects the sensor, but its output is not " +
    "the Earth's field: calibrate and use it away from iron, and check --units";
}

// The reasons of a core result (the glue's JSON, the binding's keys), in the core's order.
export function reasonsOf(r, sensor, unit, names) {
  const out = [];
  names.reasons.forEach((code, i) => {
    if ((r.reasons >>> i) & 1) {
      const refuses = !!((r.refusing >>> i) & 1);
      out.push({ code, message: message(code, r.cause[i], r.cause_value[i], r.cause_limit[i], refuses, r, sensor, unit, names), refuses });
    }
  });
  return out;
}
