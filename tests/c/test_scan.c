/**
 * @file test_scan.c
 * @brief The line scanner (include/trical_scan.h, src/scan.c): shapes and numbers of tricky
 *        lines (signs, exponents, nan/inf, decimal commas, CR/LF, NUL bytes, blanks, labels,
 *        glued numbers, bytes >= 128, a missing last LF, empty input), the size query, a short
 *        shapes buffer, a 1 MB line, and that a text scans as its lines scanned one by one.
 *
 * The expected outputs are the ones the binding's tokenizer gave before it moved here
 * (tests/python/test_scan.py compares the two on a larger corpus).
 */
#include "testkit.h"
#include "trical_scan.h"

#include <stdio.h>
#include <string.h>

typedef struct {
    const char *text;
    size_t length;
    const char *shapes;
    size_t shapes_length;
    const char *numbers;
} scan_case;

#define CASE(t, s, num) {t, sizeof(t) - 1, s, sizeof(s) - 1, num}

static const scan_case cases[] = {
    CASE("x_a,-1.5e-3,12.5x, +.5 --\nType 1e5  key\t\t-2\n", "a,0,x, 0 --\na 0 a 0\n",
         "    -1.5e-3        +.5         1e5       -2 "),
    /* signs lead a number; after a digit a sign is an operator */
    CASE("1,-2,+3\n", "0,0,0\n", "1 -2 +3 "),
    CASE("5-3 1.2.3 -.5 +. .\n", "0-0 0 0 +0 0\n", "5 3 1.2.3 -.5  . . "),
    /* exponents, with and without a sign, either case */
    CASE("-1.5E+07 2e5 3E-2\n", "0 0 0\n", "-1.5E+07 2e5 3E-2 "),
    CASE("1e 1e+ e5 .e5\n", "x x+ a 0\n", "          .e5 "),
    CASE("-e5 +e 1-e5 1e--5\n", "a a 0-a x-0\n", "       1       -5 "),
    /* nan and inf are words */
    CASE("nan,inf,-inf,NaN\n", "a,a,a,a\n", "                 "),
    /* a decimal comma is a comma between two numbers (the reader decides from the whole file) */
    CASE("1,25;-0,5;16.384,5\n", "0,0;0,0;0,0\n", "1 25 -0 5 16.384 5 "),
    /* CR is kept in the shape, LF ends the line */
    CASE("1,2,3\r\n4,5,6\r\n", "0,0,0\r\n0,0,0\r\n", "1 2 3  4 5 6  "),
    /* NUL bytes are kept */
    CASE("a\0001,2\000\n", "a\0000,0\000\n", "  1 2  "),
    /* labels: a sign before a word is the word's */
    CASE("+X UP -Z\n", "a a a\n", "         "),
    CASE("Raw:1,-2,3\n", "a:0,0,0\n", "    1 -2 3 "),
    CASE("ax=0.1 ay=-0.2 az=9.8\n", "a=0 a=0 a=0\n", "   0.1    -0.2    9.8 "),
    /* numbers glued to letters */
    CASE("0x1F 12ab 1e5x\n", "x x x\n", "               "),
    /* bytes >= 128 are letters (UTF-8 words) */
    CASE("\xc2\xb5T 12\n", "a 0\n", "    12 "),
    /* blanks: space, tab, VT, FF, collapsed to one space */
    CASE("  \t 1 \x0b\x0c 2  \n", " 0 0 \n", "    1    2   "),
    CASE("[1, 2, 3]\n((1.0, -2.0), (3, 4))\n", "[0, 0, 0]\n((0, 0), (0, 0))\n", " 1  2  3    1.0  -2.0    3  4   "),
    /* the end of the text acts as an LF; empty lines */
    CASE("1.5", "0", "1.5"),
    CASE("12ab", "x", "    "),
    CASE("\n\n", "\n\n", "  "),
    CASE("", "", ""),
};

static void test_cases(void) {
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        const scan_case *c = &cases[k];
        char shapes[128], numbers[128];
        memset(shapes, '?', sizeof shapes);
        memset(numbers, '?', sizeof numbers);
        const size_t need = trical_scan_text(c->text, c->length, NULL, 0, NULL);
        TK_CHECK_MSG(need == c->shapes_length, "case %zu: size query %zu, want %zu", k, need, c->shapes_length);
        const size_t got = trical_scan_text(c->text, c->length, shapes, sizeof shapes, numbers);
        TK_CHECK_MSG(got == need, "case %zu: %zu shape bytes, the query said %zu", k, got, need);
        TK_CHECK_MSG(got == c->shapes_length && memcmp(shapes, c->shapes, got) == 0, "case %zu: shapes '%.*s'", k,
                     (int)got, shapes);
        TK_CHECK_MSG(memcmp(numbers, c->numbers, c->length) == 0, "case %zu: numbers '%.*s'", k, (int)c->length,
                     numbers);
        TK_CHECK_MSG(shapes[got] == '?' && numbers[c->length] == '?', "case %zu: wrote past the output", k);
        /* numbers alone, shapes alone */
        char alone[128];
        memset(alone, '?', sizeof alone);
        TK_CHECK(trical_scan_text(c->text, c->length, NULL, 0, alone) == need);
        TK_CHECK(memcmp(alone, c->numbers, c->length) == 0);
        memset(alone, '?', sizeof alone);
        TK_CHECK(trical_scan_text(c->text, c->length, alone, sizeof alone, NULL) == need);
        TK_CHECK(memcmp(alone, c->shapes, need) == 0);
        /* a short shapes buffer gets the first bytes (a glued token's x included), nothing past it */
        for (size_t cap = 0; cap < need; cap++) {
            memset(alone, '?', sizeof alone);
            TK_CHECK(trical_scan_text(c->text, c->length, alone, cap, NULL) == need);
            TK_CHECK_MSG(memcmp(alone, c->shapes, cap) == 0 && alone[cap] == '?', "case %zu, capacity %zu", k, cap);
        }
    }
    /* no text: NULL is allowed with length 0 */
    TK_CHECK(trical_scan_text(NULL, 0, NULL, 0, NULL) == 0);
}

/* Random text over the bytes the scanner decides on: the whole text scans as its lines one by one. */
static void test_lines_alone(void) {
    static const char alphabet[] = "0123456789..++--eeEEaxX_Z  \t,;:=()\r\n\n\n\0\xff\x0b#";
    enum { N = 20000 };
    static char text[N], whole_s[N], whole_n[N], part_s[N], part_n[N];
    tk_rng rng;
    tk_rng_seed(&rng, 22);
    for (int round = 0; round < 20; round++) {
        for (size_t i = 0; i < N; i++) text[i] = alphabet[tk_rng_u64(&rng) % (sizeof alphabet - 1)];
        text[N - 1] = '\n';
        const size_t len = trical_scan_text(text, N, whole_s, N, whole_n);
        TK_CHECK_LE(len, (size_t)N);
        size_t start = 0, out = 0;
        for (size_t i = 0; i < N; i++) {
            if (text[i] != '\n') continue;
            out += trical_scan_text(text + start, i + 1 - start, part_s + out, N - out, part_n + start);
            start = i + 1;
        }
        TK_CHECK_INT((long)out, (long)len);
        TK_CHECK(memcmp(whole_s, part_s, len) == 0 && memcmp(whole_n, part_n, N) == 0);
    }
}

/* A 1 MB line of numbers and a 1 MB line of NUL bytes. */
static void test_long_lines(void) {
    enum { N = 1 << 20 };
    static char text[N], shapes[N], numbers[N];
    for (size_t i = 0; i < N; i++) text[i] = "-12.5e3,"[i % 8];
    const size_t len = trical_scan_text(text, N, shapes, N, numbers);
    TK_CHECK_INT((long)len, (long)(N / 4)); /* "0," per 8 bytes */
    int ok = 1;
    for (size_t i = 0; i < len; i++) ok &= shapes[i] == "0,"[i % 2];
    for (size_t i = 0; i < N; i++) ok &= numbers[i] == (text[i] == ',' ? ' ' : text[i]);
    TK_CHECK(ok);
    memset(text, 0, N);
    TK_CHECK(trical_scan_text(text, N, shapes, N, numbers) == (size_t)N);
    ok = 1;
    for (size_t i = 0; i < N; i++) ok &= shapes[i] == 0 && numbers[i] == ' ';
    TK_CHECK(ok);
}

int main(void) {
    test_cases();
    test_lines_alone();
    test_long_lines();
    return tk_finish("test_scan");
}
