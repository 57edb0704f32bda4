/**
 * @file trical_wasm.c
 * @brief The browser page's entry points into the C core (web/build.sh builds it with the core sources into
 *        web/trical.wasm). Glue only: memory for the page, the settings set by name, the result written
 *        as JSON with the keys of the Python binding's dict (python/binding/calibrate.c), so that the
 *        page's words (web/verdict.js, a port of python/trical/verdict.py) read the same record. No
 *        algorithm lives here: scanning, calibrating, judging, the stream and its settle rule are the
 *        core's.
 */
#include <stdlib.h>
#include <string.h>

#include "trical.h"
#include "trical_scan.h"
#include "judge.h"

#define EXPORT(name) __attribute__((export_name(#name)))

/* ------------------------------------------------------------------ memory */

EXPORT(tw_alloc) void *tw_alloc(size_t bytes) { return malloc(bytes ? bytes : 1); }
EXPORT(tw_free) void tw_free(void *p) { free(p); }

/* ------------------------------------------------------------------ the line scanner */

EXPORT(tw_scan) size_t tw_scan(const char *text, size_t length, char *shapes, size_t capacity, char *numbers) {
    return trical_scan_text(text, length, shapes, capacity, numbers);
}

/* The numbers of a scanner's `numbers` text (whitespace-separated, as numpy reads them) into out:
 * how many were read (at most max). */
EXPORT(tw_parse_numbers) size_t tw_parse_numbers(const char *numbers, size_t length, double *out, size_t max) {
    char *text = malloc(length + 1);
    if (!text) return 0;
    memcpy(text, numbers, length);
    text[length] = 0;
    size_t n = 0;
    char *p = text;
    while (n < max) {
        char *end;
        double v = strtod(p, &end);
        if (end == p) break;
        out[n++] = v;
        p = end;
    }
    free(text);
    return n;
}

/* ------------------------------------------------------------------ JSON out */

static char *out_buf;
static size_t out_len, out_cap;

static void put(const char *s) {
    size_t k = strlen(s);
    if (out_len + k + 1 > out_cap) {
        size_t cap = out_cap ? out_cap : 8192;
        while (out_len + k + 1 > cap) cap *= 2;
        char *b = realloc(out_buf, cap);
        if (!b) return;
        out_buf = b;
        out_cap = cap;
    }
    memcpy(out_buf + out_len, s, k + 1);
    out_len += k;
}

static void put_key(const char *key) {
    put(out_len > 1 ? ",\"" : "\"");
    put(key);
    put("\":");
}

/* A double as a string of its 16 hex digits ("x400921fb54442d18"): exact, and no printf in the module
 * (web/trical.js reads it back bit for bit). */
static void put_real(double x) {
    char b[20];
    unsigned long long u;
    memcpy(&u, &x, sizeof u);
    b[0] = '"';
    b[1] = 'x';
    for (int i = 0; i < 16; i++) b[2 + i] = "0123456789abcdef"[(u >> (60 - 4 * i)) & 15];
    b[18] = '"';
    b[19] = 0;
    put(b);
}

static void put_int(long long x) {
    char b[24];
    int k = 23;
    int neg = x < 0;
    unsigned long long u = neg ? 0ull - (unsigned long long)x : (unsigned long long)x;
    b[k] = 0;
    do {
        b[--k] = (char)('0' + u % 10);
        u /= 10;
    } while (u);
    if (neg) b[--k] = '-';
    put(b + k);
}

static void put_reals(const trical_real *v, int n) {
    put("[");
    for (int i = 0; i < n; i++) {
        if (i) put(",");
        put_real((double)v[i]);
    }
    put("]");
}

static void put_matrix(const trical_real m[3][3]) {
    put("[");
    for (int i = 0; i < 3; i++) {
        if (i) put(",");
        put_reals(m[i], 3);
    }
    put("]");
}

static void put_settings(const trical_settings *s) {
    put("{");
    trical_setting info;
    for (size_t i = 0; trical_setting_info(i, &info); i++) {
        put(i ? ",\"" : "\"");
        put(info.name);
        put("\":");
        const char *base = (const char *)s + info.offset;
        if (info.kind == TRICAL_SETTING_REAL) {
            trical_real x;
            memcpy(&x, base, sizeof x);
            put_real((double)x);
        } else if (info.kind == TRICAL_SETTING_SIZE) {
            size_t x;
            memcpy(&x, base, sizeof x);
            put_int((long long)x);
        } else {
            int x;
            memcpy(&x, base, sizeof x);
            put_int(x);
        }
    }
    put("}");
}

#define R(key, value) (put_key(key), put_real((double)(value)))
#define I(key, value) (put_key(key), put_int((long long)(value)))

static void put_result(const trical_result *r, trical_status status, const trical_settings *s) {
    out_len = 0;
    put("{");
    put_key("matrix");
    put_matrix(r->matrix);
    put_key("offset");
    put_reals(r->offset, 3);
    I("method", r->report.method);
    I("canonical", r->report.canonical);
    I("initial_estimate", r->report.initial_estimate);
    I("stop_reason", r->report.stop_reason);
    put_key("stop_reason_name");
    put("\"");
    put(trical_stop_reason_name(r->report.stop_reason) ? trical_stop_reason_name(r->report.stop_reason) : "unknown");
    put("\"");
    I("converged", r->report.converged);
    I("iterations", r->report.iterations);
    R("final_cost", r->report.final_cost);
    R("scale", r->report.scale);
    put_key("center");
    put_reals(r->report.center, 3);
    I("samples", r->samples);
    R("magnitude_rms_before", r->residuals.magnitude_rms_before);
    I("before_comparable", r->residuals.before_comparable);
    R("magnitude_rms_after", r->residuals.magnitude_rms_after);
    R("condition_number", r->report.condition_number);
    R("singular_ratio", r->report.singular_ratio);
    R("direction_spread", r->coverage.direction_spread);
    R("growth_ratio", r->report.growth_ratio);
    I("model", r->model);
    I("verdict", r->verdict);
    I("reasons", r->reasons);
    I("refusing", r->refusing);
    put_key("cause");
    put("[");
    for (int i = 0; i < TRICAL_REASON_COUNT; i++) {
        const char *name = trical_cause_name(r->cause[i]);
        put(i ? ",\"" : "\"");
        put(name ? name : "none");
        put("\"");
    }
    put("]");
    put_key("cause_value");
    put_reals(r->cause_value, TRICAL_REASON_COUNT);
    put_key("cause_limit");
    put_reals(r->cause_limit, TRICAL_REASON_COUNT);
    R("field_magnitude", r->field_magnitude);
    put_key("uncertainty_matrix");
    put_matrix(r->uncertainty.matrix);
    put_key("uncertainty_offset");
    put_reals(r->uncertainty.offset, 3);
    R("relative_se", r->uncertainty.relative_se);
    R("reading_se", r->uncertainty.reading_se);
    R("residual_rms", r->residuals.rms);
    R("residual_kurtosis", r->residuals.kurtosis);
    R("misfit_ratio", r->residuals.misfit_ratio);
    R("motion", r->motion.ratio);
    I("coverage_cells_hit", r->coverage.cells_hit);
    R("coverage_fraction", r->coverage.fraction);
    R("coverage_gap_deg", r->coverage.gap_deg);
    put_key("coverage_gap_direction");
    put_reals(r->coverage.gap_direction, 3);
    R("planar_ratio", r->coverage.planar_ratio);
    put_key("planar_normal");
    put_reals(r->coverage.planar_normal, 3);
    I("clipped", r->clipping.clipped);
    I("rejected", r->robust.rejected);
    R("robust_cut", r->robust.cut);
    put_key("rail_value");
    put_reals(&r->clipping.rail_value[0][0], 6);
    I("robust", r->robust.used);
    I("unique_samples", r->uncertainty.unique_samples);
    R("autocorrelation", r->uncertainty.autocorrelation);
    R("consistency", r->consistency.misfit);
    I("consistency_part", r->consistency.part);
    I("consistency_parts", r->consistency.parts);
    put_key("consistency_offset");
    put_reals(r->consistency.offset, 3);
    put_key("consistency_gain");
    put_reals(r->consistency.gain, 3);
    R("noise", r->motion.noise);
    R("motion_rms", r->motion.rms);
    R("quantization", r->residuals.quantization);
    R("clipping_bias", r->clipping.bias);
    I("clipping_axis", r->clipping.axis);
    R("heading_rms_deg", r->heading.rms_deg);
    R("heading_worst_deg", r->heading.worst_deg);
    R("heading_calibration_deg", r->heading.calibration_deg);
    R("heading_misfit_deg", r->heading.misfit_deg);
    R("heading_dip_deg", r->heading.dip_deg);
    I("heading_dip_source", r->heading.dip_source);
    I("status", status);
    put_key("status_text");
    put("\"");
    put(trical_status_str(status));
    put("\"");
    put_key("settings");
    put_settings(s);
    put("}");
}

EXPORT(tw_out) const char *tw_out(void) { return out_buf; }
EXPORT(tw_out_len) size_t tw_out_len(void) { return out_len; }

/* ------------------------------------------------------------------ names and constants, as JSON */

/* The stable names of codes 0 .. count - 1 (reason bits: bit i) as the JSON list under key. */
static const char *method_at(int i) { return trical_method_name((trical_method)i); }
static const char *model_at(int i) { return trical_model_name((trical_model)i); }
static const char *reason_at(int i) { return trical_reason_name((trical_reason)(1u << i)); }
static const char *verdict_at(int i) { return trical_verdict_name((trical_verdict)i); }

static void put_names(const char *key, int count, const char *(*name)(int)) {
    put_key(key);
    put("[");
    for (int i = 0; i < count; i++) {
        put(i ? ",\"" : "\"");
        put(name(i));
        put("\"");
    }
    put("]");
}

EXPORT(tw_names) const char *tw_names(void) {
    out_len = 0;
    put("{");
    put_names("methods", TRICAL_METHOD_COUNT, method_at);
    put_names("models", TRICAL_MODEL_COUNT, model_at);
    put_names("reasons", TRICAL_REASON_COUNT, reason_at);
    put_names("verdicts", 3, verdict_at);
    put_key("robust_methods"); /* the methods robust estimation works with (trical_method_robust) */
    put("[");
    for (int i = 0, k = 0; i < TRICAL_METHOD_COUNT; i++) {
        if (!trical_method_robust((trical_method)i)) continue;
        put(k++ ? ",\"" : "\"");
        put(method_at(i));
        put("\"");
    }
    put("]");
    put_key("default_method");
    put("{\"accel\":");
    put_int(trical_default_method(TRICAL_SENSOR_ACCEL));
    put(",\"mag\":");
    put_int(trical_default_method(TRICAL_SENSOR_MAG));
    put("}");
    put_key("setting_kinds");
    put("{");
    {
        trical_setting info;
        for (size_t i = 0; trical_setting_info(i, &info); i++) {
            put(i ? ",\"" : "\"");
            put(info.name);
            put("\":");
            put_int(info.kind);
        }
    }
    put("}");
    put_key("status");
    put("{");
    {
        static const struct { const char *name; int code; } codes[] = {
            {"ok", TRICAL_OK}, {"invalid_settings", TRICAL_ERROR_INVALID_SETTINGS},
            {"too_few_samples", TRICAL_ERROR_TOO_FEW_SAMPLES}, {"nonfinite_input", TRICAL_ERROR_NONFINITE_INPUT},
            {"degenerate_input", TRICAL_ERROR_DEGENERATE_INPUT}, {"not_ellipsoid", TRICAL_ERROR_NOT_ELLIPSOID},
            {"singular", TRICAL_ERROR_SINGULAR}, {"numerical", TRICAL_ERROR_NUMERICAL}, {"refused", TRICAL_ERROR_REFUSED},
            {"out_of_range", TRICAL_ERROR_OUT_OF_RANGE}, {"far_readings", TRICAL_ERROR_FAR_READINGS}};
        for (size_t i = 0; i < sizeof codes / sizeof codes[0]; i++) {
            put(i ? ",\"" : "\"");
            put(codes[i].name);
            put("\":");
            put_int(codes[i].code);
        }
    }
    put("}");
    I("range_exp", TRICAL_RANGE_EXP);
    I("coverage_cells", TRICAL_COVERAGE_CELLS);
    I("min_samples", TRICAL_MIN_SAMPLES);
    put_key("version");
    put("\"");
    put_int(TRICAL_VERSION_MAJOR);
    put(".");
    put_int(TRICAL_VERSION_MINOR);
    put(".");
    put_int(TRICAL_VERSION_PATCH);
    put("\"}");
    return out_buf;
}

/* ------------------------------------------------------------------ settings, by the Python keys */

static trical_settings settings;

/* trical_settings_default(sensor, method); method < 0: the sensor's default method. */
EXPORT(tw_settings_reset) void tw_settings_reset(int sensor, int method) {
    trical_sensor s = (trical_sensor)sensor;
    settings = trical_settings_default(s, method < 0 ? trical_default_method(s) : (trical_method)method);
}

/* One setting by its name (trical_setting_info): 1 set, 0 no such name. */
EXPORT(tw_setting) int tw_setting(const char *name, double value) {
    trical_setting info;
    for (size_t i = 0; trical_setting_info(i, &info); i++) {
        if (strcmp(info.name, name) != 0) continue;
        char *base = (char *)&settings + info.offset;
        if (info.kind == TRICAL_SETTING_REAL) {
            trical_real x = (trical_real)value;
            memcpy(base, &x, sizeof x);
        } else if (info.kind == TRICAL_SETTING_SIZE) {
            size_t x = (size_t)value;
            memcpy(base, &x, sizeof x);
        } else {
            int x = (int)value;
            memcpy(base, &x, sizeof x);
        }
        return 1;
    }
    return 0;
}

/* ------------------------------------------------------------------ calibrate */

static trical_result result;

/* trical_calibrate() of n readings (row-major doubles) with the settings set; the result as JSON at
 * tw_out() (also when it failed: its status says so). Returns the status. */
EXPORT(tw_calibrate) int tw_calibrate(const double *samples, size_t n) {
    size_t bytes = trical_workspace_size(n, settings.method);
    void *work = bytes && bytes != (size_t)-1 ? malloc(bytes) : NULL;
    memset(&result, 0, sizeof result);
    trical_status st = trical_calibrate(samples, n, &settings, work, work ? bytes : 0, NULL, &result);
    free(work);
    put_result(&result, st, &settings);
    return (int)st;
}

/* ------------------------------------------------------------------ the stream */

static void *stream_memory;
static trical_stream *stream;

/* The stream's calibrations the settle rule may compare (the page keeps which: python/trical/capture.py's
 * history, ported to web/live.js), in slots reused in turn. */
#define SLOTS 64
static trical_result slots[SLOTS];
static int next_slot;

EXPORT(tw_stream_init) int tw_stream_init(size_t capacity) {
    free(stream_memory);
    size_t bytes = trical_stream_bytes(capacity);
    stream_memory = malloc(bytes);
    next_slot = 0;
    if (!stream_memory) return -1;
    return (int)trical_stream_init(stream_memory, bytes, &stream);
}

EXPORT(tw_stream_add) int tw_stream_add(double x, double y, double z) {
    trical_real v[3] = {x, y, z};
    return (int)trical_stream_add(stream, v);
}

EXPORT(tw_stream_count) size_t tw_stream_count(void) { return trical_stream_count(stream); }
EXPORT(tw_stream_seen) size_t tw_stream_seen(void) { return trical_stream_seen(stream); }
EXPORT(tw_stream_readings) const double *tw_stream_readings(void) { return trical_stream_readings(stream); }

/* Coverage of the held readings: [fraction, gap_deg, gap_x, gap_y, gap_z] at tw_out() as JSON. */
EXPORT(tw_stream_coverage) const char *tw_stream_coverage(void) {
    trical_real f = 0, gap = 0, d[3] = {0, 0, 0};
    trical_stream_coverage(stream, &f, &gap, d);
    trical_real v[5] = {f, gap, d[0], d[1], d[2]};
    out_len = 0;
    put_reals(v, 5);
    return out_buf;
}

/* trical_stream_calibrate() with the settings set: the result as JSON at tw_out(); returns the slot
 * it is kept in (for tw_stream_settled), or -1 when it failed (its status in the JSON). */
EXPORT(tw_stream_calibrate) int tw_stream_calibrate(void) {
    size_t n = trical_stream_count(stream);
    size_t bytes = trical_workspace_size(n, settings.method);
    void *work = bytes && bytes != (size_t)-1 ? malloc(bytes) : NULL;
    trical_result *r = &slots[next_slot];
    memset(r, 0, sizeof *r);
    trical_status st = trical_stream_calibrate(stream, &settings, work, work ? bytes : 0, r);
    free(work);
    put_result(r, st, &settings);
    if (st != TRICAL_OK && st != TRICAL_ERROR_REFUSED) return -1;
    int slot = next_slot;
    next_slot = (next_slot + 1) % SLOTS;
    return slot;
}

/* trical_stream_settled(slot earlier, slot later, the settings set, tolerance). */
EXPORT(tw_stream_settled) int tw_stream_settled(int earlier, int later, double tolerance) {
    if (earlier < 0 || earlier >= SLOTS || later < 0 || later >= SLOTS) return 0;
    return trical_stream_settled(&slots[earlier], &slots[later], &settings, (trical_real)tolerance);
}

/* ------------------------------------------------------------------ coverage cells (the view) */

EXPORT(tw_coverage_cell) int tw_coverage_cell(double x, double y, double z) {
    trical_real u[3] = {x, y, z};
    return trical_coverage_cell(u);
}

EXPORT(tw_coverage_center) const char *tw_coverage_center(int cell) {
    trical_real c[3];
    trical_coverage_center(cell, c);
    out_len = 0;
    put_reals(c, 3);
    return out_buf;
}

/* out = field * M (raw - b) with the latest calibration's M, b (trical_apply). */
EXPORT(tw_apply) void tw_apply(const double *m9, const double *b3, double field, const double *raw, double *out) {
    trical_result r;
    memset(&r, 0, sizeof r);
    memcpy(r.matrix, m9, sizeof r.matrix);
    memcpy(r.offset, b3, sizeof r.offset);
    trical_apply(&r, field, raw, out);
}
