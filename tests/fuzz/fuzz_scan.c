/**
 * @file fuzz_scan.c
 * @brief libFuzzer harness over the line scanner (trical_scan_text(), include/trical_scan.h) on
 *        arbitrary bytes, and the invariants its outputs must hold.
 *
 * Invariants (a failure prints which and aborts, which libFuzzer reports as a crash):
 *  - the size query (NULL buffers) returns the length a full scan returns, at most the input's;
 *  - numbers: each byte is a space or the input's byte at that place, and a kept byte is one
 *    of a number's (a digit, '.', '+', '-', 'e', 'E'); an LF is a space;
 *  - shapes: as many LFs as the input; as many '0's as the numbers hold whitespace-separated
 *    fields (a '0' is only ever a number token's shape byte);
 *  - a short shapes buffer receives the first bytes of the shapes and nothing past its end;
 *  - the text scans as its lines scanned one by one (the live reader's use).
 *
 * Build (clang): cmake -DTRICAL_FUZZ=ON, or tests/fuzz/run.sh (which instruments the library
 * too). Without libFuzzer, fuzz_replay.c links this file and runs it on every file of
 * tests/fuzz/corpus_scan (ctest fuzz_scan_corpus).
 */
#include "trical_scan.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define MAX_BYTES (1 << 16)

#define REQUIRE(cond)                                                                                              \
    do {                                                                                                           \
        if (!(cond)) fail(#cond, __LINE__);                                                                        \
    } while (0)

static void fail(const char *what, int line) {
    fprintf(stderr, "fuzz_scan.c:%d: invariant failed: %s\n", line, what);
    abort();
}

static int number_byte(char c) {
    return (c >= '0' && c <= '9') || c == '.' || c == '+' || c == '-' || c == 'e' || c == 'E';
}

static int blank(char c) { return c == ' '; }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static char text[MAX_BYTES], shapes[MAX_BYTES + 1], numbers[MAX_BYTES + 1];
    static char part_shapes[MAX_BYTES + 1], part_numbers[MAX_BYTES + 1], short_shapes[MAX_BYTES + 1];
    if (size > MAX_BYTES) size = MAX_BYTES;
    if (size > 0) memcpy(text, data, size);

    const size_t need = trical_scan_text(text, size, NULL, 0, NULL);
    REQUIRE(need <= size);
    shapes[size] = numbers[size] = '\x7f';
    const size_t len = trical_scan_text(text, size, shapes, size, numbers);
    REQUIRE(len == need);
    REQUIRE(numbers[size] == '\x7f');

    size_t text_lf = 0, shape_lf = 0, zeros = 0, fields = 0;
    for (size_t i = 0; i < size; i++) {
        REQUIRE(numbers[i] == ' ' || (numbers[i] == text[i] && number_byte(text[i])));
        text_lf += text[i] == '\n';
        fields += !blank(numbers[i]) && (i == 0 || blank(numbers[i - 1]));
    }
    for (size_t i = 0; i < len; i++) {
        shape_lf += shapes[i] == '\n';
        zeros += shapes[i] == '0';
    }
    REQUIRE(text_lf == shape_lf);
    REQUIRE(zeros == fields);

    /* a short shapes buffer: half of them */
    const size_t cap = len / 2;
    short_shapes[cap] = '\x7f';
    REQUIRE(trical_scan_text(text, size, short_shapes, cap, NULL) == len);
    REQUIRE(memcmp(short_shapes, shapes, cap) == 0 && short_shapes[cap] == '\x7f');

    /* line by line */
    size_t start = 0, out = 0;
    for (size_t i = 0; i <= size; i++) {
        if (i < size && text[i] != '\n') continue;
        const size_t end = i < size ? i + 1 : size;
        if (end > start)
            out += trical_scan_text(text + start, end - start, part_shapes + out, size - out, part_numbers + start);
        start = end;
    }
    REQUIRE(out == len);
    REQUIRE(memcmp(part_shapes, shapes, len) == 0);
    REQUIRE(size == 0 || memcmp(part_numbers, numbers, size) == 0);
    return 0;
}
