/**
 * @file test_settings.c
 * @brief The settings' table (settings.c) against the struct: it walks trical_settings field by
 *        field (the groups' too), so a field the table misses (or one it lists twice, or with
 *        another size) fails; every default is within its range; each range's bounds are where the check
 *        refuses; the default method and the robust-capable methods.
 */
#include "testkit.h"
#include "config.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

static size_t round_up(size_t at, size_t align) { return (at + align - 1) / align * align; }

/* Every byte of trical_settings belongs to a table entry, to progress or progress_context, or to
 * the padding before a field aligned to its size, before a group (solver, judgment, robust) aligned
 * to its largest field's, and at the end, to the largest field's. The table is in the order of the
 * Python keys; the walk takes its entries in the order of their offsets. */
#define WALK_MAX 64
static void test_walk(void) {
    const size_t count = trical_setting_count();
    TK_CHECK(count >= 1 && count <= WALK_MAX);
    trical_setting by_offset[WALK_MAX];
    for (size_t i = 0; i < count && i < WALK_MAX; i++) {
        trical_setting f;
        TK_CHECK(trical_setting_info(i, &f) == 1);
        size_t k = i;
        for (; k > 0 && by_offset[k - 1].offset > f.offset; k--) by_offset[k] = by_offset[k - 1];
        by_offset[k] = f;
    }
    size_t group_align = sizeof(trical_real);
    if (sizeof(size_t) > group_align) group_align = sizeof(size_t);
    size_t at = 0, largest = sizeof(void *);
    int pointers = 0;
    for (size_t i = 0; i < count && i < WALK_MAX; i++) {
        const trical_setting f = by_offset[i];
        /* progress and progress_context come where the walk reaches them */
        while (pointers < 2) {
            const size_t ptr_at = pointers == 0 ? offsetof(trical_settings, progress)
                                                : offsetof(trical_settings, progress_context);
            if (ptr_at > f.offset) break;
            TK_CHECK_MSG(ptr_at == round_up(at, sizeof(void *)), "a field before progress pointer %d", pointers);
            at = ptr_at + sizeof(void *);
            pointers++;
        }
        const size_t size = f.size;
        if (size > largest) largest = size;
        TK_CHECK_MSG(f.offset == round_up(at, size) || f.offset == round_up(at, group_align),
                     "setting %s at %zu: a field the table misses before it (%zu)", f.name, f.offset, at);
        at = f.offset + size;
        for (size_t j = 0; j < i; j++)
            TK_CHECK_MSG(strcmp(f.name, by_offset[j].name) != 0, "setting %s listed twice", f.name);
    }
    while (pointers < 2) { /* progress and progress_context after the last setting */
        const size_t ptr_at = pointers == 0 ? offsetof(trical_settings, progress) : offsetof(trical_settings, progress_context);
        TK_CHECK_MSG(ptr_at == round_up(at, sizeof(void *)), "a field before progress pointer %d", pointers);
        at = ptr_at + sizeof(void *);
        pointers++;
    }
    TK_CHECK_INT(pointers, 2);
    TK_CHECK_MSG(round_up(at, largest) == sizeof(trical_settings), "a field the table misses after the last (%zu of %zu)",
                 at, sizeof(trical_settings));
    trical_setting none;
    TK_CHECK(trical_setting_info(count, &none) == 0);
}

/* The value of setting f in s as a real, and s with it set to x. */
static void set_value(trical_settings *s, const trical_setting *f, double x) {
    unsigned char *at = (unsigned char *)s + f->offset;
    if (f->kind == TRICAL_SETTING_REAL) {
        const trical_real v = (trical_real)x;
        memcpy(at, &v, sizeof v);
    } else if (f->kind == TRICAL_SETTING_SIZE) {
        const size_t v = (size_t)x;
        memcpy(at, &v, sizeof v);
    } else if (f->size == 1) {
        const unsigned char v = (unsigned char)x;
        memcpy(at, &v, sizeof v);
    } else {
        const int v = (int)x;
        memcpy(at, &v, sizeof v);
    }
}

/* The defaults are within range; just outside a bound (or on an open one) is refused. */
static void test_ranges(void) {
    static const trical_method methods[] = {TRICAL_METHOD_PAPER, TRICAL_METHOD_QUARTIC, TRICAL_METHOD_ELLIPSOID,
                                            TRICAL_METHOD_GN, TRICAL_METHOD_ML};
    static const trical_real readings[3 * 6] = {1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1};
    trical_result r;
    for (int sensor = 0; sensor < 2; sensor++)
        for (size_t m = 0; m < sizeof methods / sizeof methods[0]; m++) {
            const trical_settings s = trical_settings_default((trical_sensor)sensor, methods[m]);
            for (size_t i = 0; i < trical_setting_count(); i++) {
                trical_setting f;
                trical_setting_info(i, &f);
                trical_real x = 0;
                if (f.kind == TRICAL_SETTING_REAL) memcpy(&x, (const unsigned char *)&s + f.offset, sizeof x);
                const int inside = ((f.bounds & TRICAL_SETTING_LO_OPEN) ? x > f.lo : x >= f.lo) &&
                                   ((f.bounds & TRICAL_SETTING_HI_OPEN) ? x < f.hi : x <= f.hi);
                if (f.kind == TRICAL_SETTING_REAL) TK_CHECK_MSG(inside, "default %s out of its range", f.name);
            }
        }
    const trical_settings base = trical_settings_default(TRICAL_SENSOR_MAG, TRICAL_METHOD_GN);
    for (size_t i = 0; i < trical_setting_count(); i++) {
        trical_setting f;
        trical_setting_info(i, &f);
        if (f.kind != TRICAL_SETTING_REAL) continue;
        trical_settings s = base;
        /* on an open lower bound, or just below a closed one */
        set_value(&s, &f, (f.bounds & TRICAL_SETTING_LO_OPEN) ? f.lo : f.lo - 1e-3 * (fabs(f.lo) + 1));
        TK_CHECK_MSG(trical_calibrate(readings, 6, &s, NULL, 0, NULL, &r) == TRICAL_ERROR_INVALID_SETTINGS,
                     "%s below its range accepted", f.name);
        s = base;
        set_value(&s, &f, isinf(f.hi) ? (double)NAN : (f.bounds & TRICAL_SETTING_HI_OPEN) ? f.hi : f.hi * 1.001);
        TK_CHECK_MSG(trical_calibrate(readings, 6, &s, NULL, 0, NULL, &r) == TRICAL_ERROR_INVALID_SETTINGS,
                     "%s above its range accepted", f.name);
    }
}

static void test_methods(void) {
    TK_CHECK_INT(trical_default_method(TRICAL_SENSOR_MAG), TRICAL_METHOD_ML);
    TK_CHECK_INT(trical_default_method(TRICAL_SENSOR_ACCEL), TRICAL_METHOD_GN);
    TK_CHECK_INT(trical_method_robust(TRICAL_METHOD_PAPER), 0);
    TK_CHECK_INT(trical_method_robust(TRICAL_METHOD_QUARTIC), 0);
    TK_CHECK_INT(trical_method_robust(TRICAL_METHOD_GN), TRICAL_WITH_ROBUST);
    TK_CHECK_INT(trical_method_robust(TRICAL_METHOD_ML), TRICAL_WITH_ROBUST);
    TK_CHECK_INT(trical_method_robust(TRICAL_METHOD_ELLIPSOID), TRICAL_WITH_ROBUST);
}

int main(void) {
    test_walk();
    test_ranges();
    test_methods();
    return tk_finish("test_settings");
}
