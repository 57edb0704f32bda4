/* Text output of the firmware example without printf: "key = value ..." lines that
 * run-qemu.sh reads back (check.py). */
#ifndef CONSOLE_H
#define CONSOLE_H

#include <stddef.h>

#include "trical.h"

/** "key = text\n". */
void console_text(const char *key, const char *text);

/** "key = value\n" for an unsigned integer. */
void console_uint(const char *key, unsigned long value);

/** "key = v0 v1 ...\n", each with 9 significant digits (enough to tell floats apart). */
void console_reals(const char *key, const trical_real *values, size_t count);

#endif /* CONSOLE_H */
