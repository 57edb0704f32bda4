/**
 * @file stream.c
 * @brief The stream calibrator: readings go in one at a time, a fixed buffer in the
 *        caller's memory keeps a spatially spread subset, coverage is known at every
 *        step, and trical_calibrate() runs on the subset on demand (with its verdict).
 *
 * Memory: one caller-owned block, trical_stream_bytes(capacity) bytes: this state, then
 * 3 * capacity readings (trical_real), then one cell index (a byte) per reading. Nothing
 * else, however long the recording runs.
 *
 * Spread. Each reading is binned in the equal-area cell (coverage.c) of its direction
 * about the centre of a sphere fit to the readings held (problem.c's fit, rerun when the
 * count doubles while the buffer fills and every capacity / 2 readings after; the held
 * readings are rebinned then). While the buffer has room every reading is kept. Once it is
 * full, the cells are kept even (water-filling): a reading whose cell holds fewer than the
 * fullest cell evicts a reading of the fullest; in a cell among the fullest it is kept by
 * reservoir sampling (Vitter's algorithm R: the k-th reading the cell has seen replaces one
 * of its m held readings with probability m / k), so that every cell holds a uniform sample
 * of its own readings over the whole recording, not the latest ones (a slow drift of the
 * offset would otherwise bias the result toward the end). The random numbers come from a
 * fixed-seed xorshift32: the same readings always leave the same buffer. Thinning of
 * first-come kind, as devices use today, keeps whatever the user dwelt on first.
 */
#include "trical_internal.h"

#include <stdint.h>
#include <string.h>

struct trical_stream {
    size_t capacity;  /* readings the buffer holds */
    size_t count;     /* readings held */
    size_t seen;      /* readings added */
    size_t next_fit;  /* seen at the next sphere fit */
    int fitted;       /* center holds a sphere fit */
    uint32_t random;  /* xorshift32 state */
    trical_real center[3]; /* binning centre, input units */
    uint16_t per_cell[TRICAL_COVERAGE_CELLS];       /* readings held per cell */
    uint32_t seen_per_cell[TRICAL_COVERAGE_CELLS];  /* readings seen per cell since it was last binned */
    /* then 3 * capacity readings and capacity cell indices: no pointers, so that the block can
     * be copied or kept in non-volatile memory as it is */
};

/* The state takes TRICAL_STREAM_STATE_BYTES (a multiple of any trical_real's size), so that a
 * firmware can size its memory at compile time; the readings follow it, aligned. */
typedef char trical_stream_state_fits[sizeof(struct trical_stream) <= TRICAL_STREAM_STATE_BYTES &&
                                              TRICAL_STREAM_STATE_BYTES % sizeof(trical_real) == 0
                                          ? 1
                                          : -1];

static size_t state_bytes(void) { return TRICAL_STREAM_STATE_BYTES; }

static trical_real *stream_readings(const trical_stream *s) {
    return (trical_real *)(void *)((unsigned char *)(uintptr_t)s + state_bytes());
}

static uint8_t *stream_cells(const trical_stream *s) {
    return (uint8_t *)(stream_readings(s) + 3 * s->capacity);
}

size_t trical_stream_bytes(size_t capacity) {
    if (capacity > TRICAL_STREAM_MAX_CAPACITY) return 0;
    return TRICAL_STREAM_BYTES(capacity);
}

size_t trical_stream_capacity(size_t bytes) {
    const size_t capacity = bytes <= state_bytes() ? 0 : (bytes - state_bytes()) / (3 * sizeof(trical_real) + 1);
    return capacity < TRICAL_STREAM_MAX_CAPACITY ? capacity : TRICAL_STREAM_MAX_CAPACITY;
}

trical_status trical_stream_init(void *memory, size_t bytes, trical_stream **stream) {
    if (!memory || !stream) return TRICAL_ERROR_NULL_ARGUMENT;
    if ((uintptr_t)memory % sizeof(trical_real) != 0 || (uintptr_t)memory % sizeof(size_t) != 0)
        return TRICAL_ERROR_WORKSPACE_MISALIGNED;
    const size_t capacity = trical_stream_capacity(bytes);
    if (capacity < 2 * TRICAL_MIN_SAMPLES) return TRICAL_ERROR_WORKSPACE_TOO_SMALL;
    trical_stream *s = memory;
    memset(s, 0, sizeof *s);
    s->capacity = capacity;
    s->next_fit = TRICAL_MIN_SAMPLES;
    s->random = 2463534242u; /* Marsaglia's seed */
    *stream = s;
    return TRICAL_OK;
}

/* xorshift32 (Marsaglia 2003): a uniform integer in [0, n). */
static uint32_t stream_random(trical_stream *s, uint32_t n) {
    uint32_t x = s->random;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    s->random = x;
    return (uint32_t)(((uint64_t)x * n) >> 32);
}

/* The slot of the r-th (0-based) held reading of a cell. */
static size_t stream_slot(const trical_stream *s, int cell, uint32_t r) {
    const uint8_t *cells = stream_cells(s);
    for (size_t k = 0; k < s->count; k++)
        if (cells[k] == cell && r-- == 0) return k;
    return 0; /* not reached: r < per_cell[cell] */
}

static uint8_t stream_cell(const trical_stream *s, const trical_real y[3]) {
    if (!s->fitted) return 0;
    trical_real d[3] = {y[0] - s->center[0], y[1] - s->center[1], y[2] - s->center[2]};
    const trical_real r = TRICAL_SQRT(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(r > 0)) return 0;
    for (int i = 0; i < 3; i++) d[i] /= r;
    return (uint8_t)trical_coverage_cell(d);
}

/* The sphere fit of the readings held, and every held reading binned about its centre. */
static void stream_refit(trical_stream *s) {
    trical_real *y = stream_readings(s);
    uint8_t *cells = stream_cells(s);
    trical_problem p;
    if (trical_problem_init(&p, y, s->count) != TRICAL_OK) return; /* keep the old centre */
    memcpy(s->center, p.center, sizeof s->center);
    s->fitted = 1;
    memset(s->per_cell, 0, sizeof s->per_cell);
    for (size_t k = 0; k < s->count; k++) {
        cells[k] = stream_cell(s, y + 3 * k);
        s->per_cell[cells[k]]++;
    }
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) s->seen_per_cell[j] = s->per_cell[j];
}

trical_status trical_stream_add(trical_stream *s, const trical_real reading[3]) {
    if (!s || !reading) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!trical_all_finite(reading, 3)) return TRICAL_ERROR_NONFINITE_INPUT;
    trical_real *y = stream_readings(s);
    uint8_t *cells = stream_cells(s);
    const uint8_t cell = stream_cell(s, reading);
    size_t slot = s->count;
    if (s->seen_per_cell[cell] < UINT32_MAX) s->seen_per_cell[cell]++;
    int keep = 1;
    if (s->count < s->capacity) {
        s->count++;
    } else {
        int victim = cell;
        for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++)
            if (s->per_cell[j] > s->per_cell[victim]) victim = j;
        if (victim == cell) /* algorithm R within the cell */
            keep = stream_random(s, s->seen_per_cell[cell]) < s->per_cell[cell];
        if (keep) {
            slot = stream_slot(s, victim, stream_random(s, s->per_cell[victim]));
            s->per_cell[victim]--;
        }
    }
    if (keep) {
        memcpy(y + 3 * slot, reading, 3 * sizeof *reading);
        cells[slot] = cell;
        s->per_cell[cell]++;
    }
    s->seen++;
    /* Refit at 10, 20, 40, ... readings while the buffer fills (count == seen then), then every
     * capacity / 2 readings. */
    if (s->seen >= s->next_fit) {
        stream_refit(s);
        s->next_fit = s->seen < s->capacity ? 2 * s->seen : s->seen + s->capacity / 2;
        if (s->seen < s->capacity && s->next_fit > s->capacity) s->next_fit = s->capacity;
    }
    return TRICAL_OK;
}

size_t trical_stream_count(const trical_stream *s) { return s ? s->count : 0; }

size_t trical_stream_seen(const trical_stream *s) { return s ? s->seen : 0; }

const trical_real *trical_stream_readings(const trical_stream *s) { return s ? stream_readings(s) : NULL; }

void trical_stream_coverage(const trical_stream *s, trical_real *fraction, trical_real *gap_deg,
                            trical_real gap_direction[3]) {
    uint32_t hit[(TRICAL_COVERAGE_CELLS + 31) / 32] = {0};
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++)
        if (s->fitted && s->per_cell[j] > 0) hit[j / 32] |= (uint32_t)1 << (j % 32);
    int cells_hit = 0;
    trical_real deg, dir[3];
    trical_coverage_gap(hit, &cells_hit, &deg, dir);
    if (fraction) *fraction = (trical_real)cells_hit / TRICAL_COVERAGE_CELLS;
    if (gap_deg) *gap_deg = deg;
    if (gap_direction) memcpy(gap_direction, dir, sizeof dir);
}

trical_status trical_stream_calibrate(const trical_stream *s, const trical_settings *settings, void *workspace,
                                      size_t workspace_bytes, trical_result *result) {
    if (!s || !result) return TRICAL_ERROR_NULL_ARGUMENT;
    return trical_calibrate(stream_readings(s), s->count, settings, workspace, workspace_bytes, NULL, result);
}
