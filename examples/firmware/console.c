#include "console.h"

#include "board.h"

/* Appends the decimal digits of v to out; returns the new end. */
static char *put_uint(char *out, unsigned long long v) {
    char digits[24];
    int count = 0;
    do {
        digits[count++] = (char)('0' + (int)(v % 10u));
        v /= 10u;
    } while (v > 0);
    while (count > 0) *out++ = digits[--count];
    return out;
}

/* x as d.dddddddde+XX (9 significant digits). The arithmetic is in double (software double on
 * a Cortex-M, outside the calibration): its rounding, a few units of 1e-16, does not reach
 * the ninth digit. */
static char *put_real(char *out, double x) {
    if (x != x) {
        const char *nan = "nan";
        while (*nan) *out++ = *nan++;
        return out;
    }
    if (x < 0) {
        *out++ = '-';
        x = -x;
    }
    if (x > 1.7e308) {
        const char *inf = "inf";
        while (*inf) *out++ = *inf++;
        return out;
    }
    int exponent = 0;
    if (x > 0) {
        while (x >= 10) {
            x /= 10;
            exponent++;
        }
        while (x < 1) {
            x *= 10;
            exponent--;
        }
    }
    unsigned long long m = (unsigned long long)(x * 1e8 + 0.5); /* 9 digits */
    if (m >= 1000000000ull) {                                  /* 9.999999995 rounded up */
        m /= 10u;
        exponent++;
    }
    char digits[12];
    char *end = put_uint(digits, m);
    *out++ = digits[0];
    *out++ = '.';
    for (char *d = digits + 1; d < end; d++) *out++ = *d;
    *out++ = 'e';
    *out++ = exponent < 0 ? '-' : '+';
    const unsigned e = (unsigned)(exponent < 0 ? -exponent : exponent);
    if (e < 10u) *out++ = '0';
    return put_uint(out, e);
}

static char *put_key(char *out, const char *key) {
    while (*key) *out++ = *key++;
    *out++ = ' ';
    *out++ = '=';
    return out;
}

void console_text(const char *key, const char *text) {
    board_print(key);
    board_print(" = ");
    board_print(text);
    board_print("\n");
}

void console_uint(const char *key, unsigned long value) {
    char line[96];
    char *out = put_key(line, key);
    *out++ = ' ';
    out = put_uint(out, value);
    *out++ = '\n';
    *out = 0;
    board_print(line);
}

void console_reals(const char *key, const trical_real *values, size_t count) {
    board_print(key);
    board_print(" =");
    for (size_t i = 0; i < count; i++) {
        char text[32] = {' '};
        *put_real(text + 1, (double)values[i]) = 0;
        board_print(text);
    }
    board_print("\n");
}
