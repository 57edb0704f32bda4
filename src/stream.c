/**
 * @file stream.c
 * @brief The stream calibrator: readings go in one at a time, a fixed buffer in the
 *        caller's memory keeps a subset spread over the directions and over the whole
 *        recording in time, coverage is known at every step, and trical_calibrate() runs
 *        on the subset on demand (with its verdict, time consistency included).
 *
 * Memory: one caller-owned block, trical_stream_bytes(capacity) bytes: this state, then
 * 3 * capacity readings (trical_real), then one cell index (a byte) and one key (16 bits) per
 * reading. Nothing else, however long the recording runs.
 *
 * Spread over the directions. Each reading is binned in the equal-area cell (coverage.c) of its
 * direction about the centre of a sphere fit to the readings held (problem.c's fit, rerun when
 * the count doubles while the buffer fills and every capacity / 2 readings after; the held
 * readings are rebinned then). While the buffer has room every reading is kept. Once it is full,
 * the cells are kept even (water-filling): a reading is kept at the cost of one of the fullest
 * cell's.
 *
 * Spread over time. Every reading draws a random key (16 bits, a fixed-seed xorshift32: the same
 * readings always leave the same buffer), and each cell keeps the readings of the smallest keys
 * among all it has seen (bottom-k sampling): the fullest cell gives up its largest key, and
 * remembers it as its threshold; a reading whose key is at or above its cell's threshold is not
 * kept (it would not be among the smallest). A cell's held readings are then exactly those of its
 * history whose key lies below its threshold: a uniform sample of them over the whole recording,
 * not the latest ones (a slow drift of the offset, or a change of state, is seen in its true
 * proportion, and the consistency test can see it). The buffer stays in the order the readings
 * came (a reading given up is closed over, the new one goes at the end), so that the readings
 * held are a time-ordered log. Thinning of first-come kind, as devices use today, keeps whatever
 * the user dwelt on first; keeping the newest forgets the start of the recording.
 */
#include "config.h"
#include "linalg.h"
#include "problem.h"
#include "judge.h"

#include <stdint.h>
#include <string.h>

/* Keys are 0 .. STREAM_KEYS - 1; a threshold of STREAM_KEYS keeps every key. */
#define STREAM_KEYS 65535u

struct trical_stream {
    size_t capacity;  /* readings the buffer holds */
    size_t count;     /* readings held */
    size_t seen;      /* readings added */
    size_t next_fit;  /* seen at the next sphere fit */
    int fitted;       /* center holds a sphere fit */
    uint32_t random;  /* xorshift32 state */
    trical_real center[3]; /* binning centre, input units */
    uint16_t per_cell[TRICAL_COVERAGE_CELLS];   /* readings held per cell */
    uint16_t threshold[TRICAL_COVERAGE_CELLS];  /* keys at or above it are not kept (STREAM_KEYS: all) */
    /* then 3 * capacity readings, capacity cell indices and capacity keys: no pointers, so that
     * the block can be copied or kept in non-volatile memory as it is */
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

/* The keys: two bytes each after the cells (read and written bytewise: no alignment needed). */
static unsigned char *stream_keys(const trical_stream *s) { return stream_cells(s) + s->capacity; }

static uint16_t key_at(const trical_stream *s, size_t k) {
    const unsigned char *b = stream_keys(s) + 2 * k;
    return (uint16_t)(b[0] | (unsigned)b[1] << 8);
}

static void key_put(trical_stream *s, size_t k, uint16_t key) {
    unsigned char *b = stream_keys(s) + 2 * k;
    b[0] = (unsigned char)(key & 0xff);
    b[1] = (unsigned char)(key >> 8);
}

size_t trical_stream_bytes(size_t capacity) {
    if (capacity > TRICAL_STREAM_MAX_CAPACITY) return 0;
    return TRICAL_STREAM_BYTES(capacity);
}

size_t trical_stream_capacity(size_t bytes) {
    const size_t capacity = bytes <= state_bytes() ? 0 : (bytes - state_bytes()) / (3 * sizeof(trical_real) + 3);
    return capacity < TRICAL_STREAM_MAX_CAPACITY ? capacity : TRICAL_STREAM_MAX_CAPACITY;
}

trical_status trical_stream_init(void *memory, size_t bytes, trical_stream **stream) {
    if (!memory || !stream) return TRICAL_ERROR_NULL_ARGUMENT;
    if ((uintptr_t)memory % sizeof(trical_real) != 0 || (uintptr_t)memory % sizeof(size_t) != 0)
        return TRICAL_ERROR_WORKSPACE_MISALIGNED;
    const size_t capacity = trical_stream_capacity(bytes);
    if (capacity < TRICAL_STREAM_MIN_CAPACITY) return TRICAL_ERROR_WORKSPACE_TOO_SMALL;
    trical_stream *s = memory;
    memset(s, 0, sizeof *s);
    s->capacity = capacity;
    s->next_fit = TRICAL_STREAM_MIN_CAPACITY / 2;
    s->random = 2463534242u; /* Marsaglia's seed */
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++) s->threshold[j] = STREAM_KEYS;
    *stream = s;
    return TRICAL_OK;
}

/* xorshift32 (Marsaglia 2003): a key in [0, STREAM_KEYS). */
static uint16_t stream_key(trical_stream *s) {
    uint32_t x = s->random;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    s->random = x;
    return (uint16_t)(((uint64_t)x * STREAM_KEYS) >> 32);
}

static uint8_t stream_cell(const trical_stream *s, const trical_real y[3]) {
    if (!s->fitted) return 0;
    trical_real d[3] = {y[0] - s->center[0], y[1] - s->center[1], y[2] - s->center[2]};
    const trical_real r = TRICAL_SQRT(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(r > 0)) return 0;
    for (int i = 0; i < 3; i++) d[i] /= r;
    return (uint8_t)trical_coverage_cell(d);
}

/* The sphere fit of the readings held, and every held reading binned about its centre. A cell's
 * threshold stays where its readings stayed (the centre settles once the sphere is covered); a cell
 * that a reading left or entered is another place now: its threshold becomes one above the largest
 * key it holds (as if those were the smallest keys of its history), every key when it holds none. */
static void stream_refit(trical_stream *s) {
    trical_real *y = stream_readings(s);
    uint8_t *cells = stream_cells(s);
    trical_problem p;
    if (trical_problem_init(&p, y, s->count) != TRICAL_OK) return; /* keep the old centre */
    const int was_fitted = s->fitted;
    memcpy(s->center, p.center, sizeof s->center);
    s->fitted = 1;
    memset(s->per_cell, 0, sizeof s->per_cell);
    uint32_t moved[(TRICAL_COVERAGE_CELLS + 31) / 32] = {0};
    for (size_t k = 0; k < s->count; k++) {
        const uint8_t cell = stream_cell(s, y + 3 * k);
        if (cell != cells[k] || !was_fitted) {
            moved[cell / 32] |= (uint32_t)1 << (cell % 32);
            moved[cells[k] / 32] |= (uint32_t)1 << (cells[k] % 32);
        }
        cells[k] = cell;
        s->per_cell[cell]++;
    }
    if (s->count < s->capacity) return; /* filling: nothing given up yet, every key kept */
    for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++)
        if (moved[j / 32] >> (j % 32) & 1) s->threshold[j] = s->per_cell[j] ? 0 : STREAM_KEYS;
    for (size_t k = 0; k < s->count; k++) {
        const uint8_t cell = cells[k];
        const uint16_t above = (uint16_t)(key_at(s, k) + 1);
        if ((moved[cell / 32] >> (cell % 32) & 1) && above > s->threshold[cell]) s->threshold[cell] = above;
    }
}

/* The held reading of cell with the largest key (the cell holds one). */
static size_t stream_largest(const trical_stream *s, int cell) {
    const uint8_t *cells = stream_cells(s);
    size_t best = 0;
    int found = 0;
    for (size_t k = 0; k < s->count; k++)
        if (cells[k] == cell && (!found || key_at(s, k) > key_at(s, best))) {
            best = k;
            found = 1;
        }
    return best;
}

/* Give up held reading k: the ones after it move down one place (the buffer keeps its time order). */
static void stream_remove(trical_stream *s, size_t k) {
    trical_real *y = stream_readings(s);
    uint8_t *cells = stream_cells(s);
    const size_t after = s->count - k - 1;
    memmove(y + 3 * k, y + 3 * (k + 1), 3 * after * sizeof *y);
    memmove(cells + k, cells + k + 1, after);
    memmove(stream_keys(s) + 2 * k, stream_keys(s) + 2 * (k + 1), 2 * after);
    s->count--;
}

trical_status trical_stream_add(trical_stream *s, const trical_real reading[3]) {
    if (!s || !reading) return TRICAL_ERROR_NULL_ARGUMENT;
    if (!trical_all_finite(reading, 3)) return TRICAL_ERROR_NONFINITE_INPUT;
    const uint8_t cell = stream_cell(s, reading);
    const uint16_t key = stream_key(s);
    int keep = s->count < s->capacity || key < s->threshold[cell]; /* room: every reading */
    if (keep && s->count == s->capacity) {
        int victim = cell; /* the fullest cell gives up its largest key (this cell, on a tie) */
        for (int j = 0; j < TRICAL_COVERAGE_CELLS; j++)
            if (s->per_cell[j] > s->per_cell[victim]) victim = j;
        const size_t largest = stream_largest(s, victim);
        const uint16_t largest_key = key_at(s, largest);
        if (victim == cell && key > largest_key) {
            keep = 0; /* the new reading is this cell's largest key: it goes */
            s->threshold[cell] = key;
        } else {
            s->threshold[victim] = largest_key < s->threshold[victim] ? largest_key : s->threshold[victim];
            s->per_cell[victim]--;
            stream_remove(s, largest);
        }
    }
    if (keep) {
        const size_t slot = s->count++;
        memcpy(stream_readings(s) + 3 * slot, reading, 3 * sizeof *reading);
        stream_cells(s)[slot] = cell;
        key_put(s, slot, key);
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
        if (s && s->fitted && s->per_cell[j] > 0) hit[j / 32] |= (uint32_t)1 << (j % 32);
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

int trical_stream_settled(const trical_result *a, const trical_result *b, const trical_settings *settings,
                          trical_real tolerance) {
    if (!a || !b || !settings || a->verdict == TRICAL_VERDICT_REFUSED || b->verdict == TRICAL_VERDICT_REFUSED ||
        a->model != b->model || a->report.canonical != b->report.canonical || !(b->coverage.gap_deg <= settings->judgment.coverage_gap_deg))
        return 0;
    for (int i = 0; i < 3; i++) {
        if (!(TRICAL_FABS(b->offset[i] - a->offset[i]) <= tolerance * b->uncertainty.offset[i])) return 0;
        for (int j = 0; j < 3; j++)
            if (!(TRICAL_FABS(b->matrix[i][j] - a->matrix[i][j]) <= tolerance * b->uncertainty.matrix[i][j])) return 0;
    }
    return 1;
}
