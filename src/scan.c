/**
 * @file scan.c
 * @brief The line scanner (include/trical_scan.h): every line's shape and the bytes of its
 *        numbers, in one pass over a text's bytes.
 *
 * Each byte is classified once; a sign and an e/E are decided by the classes of the two bytes
 * before and after them (outside the text: an LF). A token in progress is remembered by its
 * first byte and the position of its shape byte, which becomes `x` (and its bytes spaces in
 * the numbers) when a number token turns out glued to letters.
 */
#include "trical_scan.h"

#include <string.h>

/* Byte classes, in this order: the classes from B_DIGIT up are the bytes a token is made of. */
enum { B_OTHER, B_SPACE, B_NL, B_SIGN, B_DIGIT, B_DOT, B_E, B_WORD };

/* The class of every byte: digits, '.', '+' '-', 'e' 'E', letters ('a'-'z', 'A'-'Z', '_' and every
 * byte >= 128), blanks (space, tab, VT, FF), LF, and the others. */
#define DG B_DIGIT
#define DT B_DOT
#define SG B_SIGN
#define EE B_E
#define WD B_WORD
#define SP B_SPACE
#define NL B_NL
#define OT B_OTHER
static const unsigned char byte_classes[256] = {
    OT, OT, OT, OT, OT, OT, OT, OT, OT, SP, NL, SP, SP, OT, OT, OT, /* 0x00 */
    OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, /* 0x10 */
    SP, OT, OT, OT, OT, OT, OT, OT, OT, OT, OT, SG, OT, SG, DT, OT, /* 0x20 */
    DG, DG, DG, DG, DG, DG, DG, DG, DG, DG, OT, OT, OT, OT, OT, OT, /* 0x30 */
    OT, WD, WD, WD, WD, EE, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0x40 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, OT, OT, OT, OT, WD, /* 0x50 */
    OT, WD, WD, WD, WD, EE, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0x60 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, OT, OT, OT, OT, OT, /* 0x70 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0x80 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0x90 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0xa0 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0xb0 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0xc0 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0xd0 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0xe0 */
    WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, WD, /* 0xf0 */
};
#undef DG
#undef DT
#undef SG
#undef EE
#undef WD
#undef SP
#undef NL
#undef OT

static unsigned char byte_class(unsigned char c) { return byte_classes[c]; }

/* The class of the byte k before / after position i (an LF outside the text). */
static unsigned char class_before(const unsigned char *b, size_t i, size_t k) {
    return i >= k ? byte_class(b[i - k]) : (unsigned char)B_NL;
}

static unsigned char class_after(const unsigned char *b, size_t n, size_t i, size_t k) {
    return n - i > k ? byte_class(b[i + k]) : (unsigned char)B_NL;
}

size_t trical_scan_text(const char *text, size_t length, char *shapes, size_t shapes_capacity, char *numbers) {
    const unsigned char *b = (const unsigned char *)text;
    const size_t n = text ? length : 0;
    if (!shapes) shapes_capacity = 0;
    size_t len = 0;                   /* shape bytes so far (written while below the capacity) */
    int in_token = 0;                 /* a token is in progress: */
    size_t tok_start = 0, tok_out = 0; /* its first byte, its shape byte */
    int tok_number = 0, tok_glued = 0;
    for (size_t i = 0; i < n; i++) {
        const unsigned char c = byte_class(b[i]);
        int tok = c >= B_DIGIT, exp_e = 0, sign_word = 0;
        if (c == B_SIGN) {
            const unsigned char p1 = class_before(b, i, 1), p2 = class_before(b, i, 2);
            const unsigned char n1 = class_after(b, n, i, 1), n2 = class_after(b, n, i, 2);
            const int lead = p1 < B_DIGIT && (n1 == B_DIGIT || (n1 == B_DOT && n2 == B_DIGIT));
            const int expo = p1 == B_E && (p2 == B_DIGIT || p2 == B_DOT) && n1 == B_DIGIT;
            sign_word = p1 < B_DIGIT && (n1 == B_WORD || n1 == B_E); /* a label such as +X or -Z */
            tok = lead || expo || sign_word;
        } else if (c == B_E) {
            const unsigned char p1 = class_before(b, i, 1);
            const unsigned char n1 = class_after(b, n, i, 1), n2 = class_after(b, n, i, 2);
            exp_e = (p1 == B_DIGIT || p1 == B_DOT) && (n1 == B_DIGIT || (n1 == B_SIGN && n2 == B_DIGIT));
        }
        if (in_token && !tok) { /* the token ended at i */
            if (tok_number && tok_glued) {
                if (tok_out < shapes_capacity) shapes[tok_out] = 'x';
                if (numbers) memset(numbers + tok_start, ' ', i - tok_start);
            }
            in_token = 0;
        }
        if (tok) {
            if (!in_token) {
                in_token = 1;
                tok_start = i;
                tok_out = len;
                tok_number = c == B_DIGIT || c == B_DOT || (c == B_SIGN && !sign_word);
                tok_glued = 0;
                if (len < shapes_capacity) shapes[len] = tok_number ? '0' : 'a';
                len++;
            }
            if (tok_number && (c == B_WORD || (c == B_E && !exp_e))) tok_glued = 1;
            if (numbers) numbers[i] = tok_number ? (char)b[i] : ' ';
        } else {
            if (numbers) numbers[i] = ' ';
            if (c == B_SPACE) {
                if (class_after(b, n, i, 1) != B_SPACE) {
                    if (len < shapes_capacity) shapes[len] = ' ';
                    len++;
                }
            } else {
                if (len < shapes_capacity) shapes[len] = (char)b[i];
                len++;
            }
        }
    }
    if (in_token && tok_number && tok_glued) {
        if (tok_out < shapes_capacity) shapes[tok_out] = 'x';
        if (numbers) memset(numbers + tok_start, ' ', n - tok_start);
    }
    return len;
}
