/**
 * @file trical_scan.h
 * @brief The line scanner: one pass over a text log's bytes giving every line's shape and the
 *        bytes of its numbers, the first step of reading a log (python/trical/table.py, the
 *        live reader, a firmware's console).
 *
 * A line's shape is the line with every number made `0`, every word `a`, every number with
 * letters in it (`12.5x`) `x` and every run of blanks one space; other bytes are kept. The data
 * rows of a log are the lines sharing its most common shape (`ax,ay,az` is `a,a,a`, `1,-2.5,3e4`
 * is `0,0,0`, `Raw:1,2,3` is `a:0,0,0`).
 *
 * Tokens: a token is a run of digits, dots and letters (`a`-`z`, `A`-`Z`, `_` and every byte
 * >= 128). It is a number when it starts with a digit, a dot or a sign that leads a number,
 * else a word. A sign belongs to a token when it leads a number (`-5`, `+.5`: not after a
 * digit, dot or letter), leads a word (`+X`, `-Z`: the token is then a word) or is an
 * exponent's (`1e-5`); an `e`/`E` between a mantissa and an exponent is the number's. A number
 * token holding another letter (`12.5x`, `1e`, `0x1F`) is glued: shape `x`, not a number. So
 * `nan` and `inf` are words; `1,25` (a decimal comma) is two numbers and a comma (`0,0`): the
 * reader decides about decimal commas from the shapes of the whole file. Blanks are space, tab,
 * VT and FF; a line ends at LF only (CR is an ordinary byte, kept in the shape: a CRLF file's
 * lines all end in `\r`). NUL and every other byte that is neither blank, LF, sign nor token
 * byte is kept as it is in the shape.
 *
 * Lines are independent: the scan of a text is the concatenation of the scans of its lines
 * (each with its LF), so a live reader may scan line by line and a file reader all at once.
 * The end of the text acts as an LF (a last line without one scans as if it had it, but no LF
 * is written).
 *
 * Numbers come back as their bytes, not as values: `numbers` is the text with every byte that
 * is not part of a number (and every LF) made a space, so that a parser of whitespace-separated
 * numbers (strtod, strtof, numpy) reads exactly the numbers, in order. The scanner thus returns
 * the same bytes in the double and the float build (it has no trical_real in it) and holds no
 * conversion, no rounding and no locale: converting is the caller's, in the caller's type.
 *
 * C99, no heap, no I/O, no state; its own object file (src/scan.c), which a firmware that does
 * not call it does not link. Independent of trical.h.
 */
#ifndef TRICAL_SCAN_H
#define TRICAL_SCAN_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Scans text[0 .. length) (any bytes, NUL included).
 *
 * @param text            the bytes; may be NULL when length is 0
 * @param length          their count
 * @param shapes          where the shapes go (the lines' shapes, each line's ended by its LF as
 *                        in text), or NULL
 * @param shapes_capacity bytes at shapes (0 when shapes is NULL). A shape is never longer than
 *                        its line, so `length` bytes always suffice; a smaller buffer receives
 *                        the first shapes_capacity bytes of the shapes (like snprintf)
 * @param numbers         NULL, or exactly `length` bytes: the text with every byte that is not
 *                        part of a number made a space
 * @return the length of the shapes in bytes (the same whatever the buffers): call with NULL
 *         buffers to learn it, then again with a buffer that big.
 */
size_t trical_scan_text(const char *text, size_t length, char *shapes, size_t shapes_capacity, char *numbers);

#ifdef __cplusplus
}
#endif

#endif /* TRICAL_SCAN_H */
