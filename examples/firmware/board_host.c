/* The board interface on a desktop: the reference (double) build that run-qemu.sh compares
 * the device against. Nothing is measured here. */
#include <stdio.h>
#include <stdlib.h>

#include "board.h"

const char board_name[] = "host";
const int board_measures = 0;

void board_print(const char *text) { fputs(text, stdout); }

void board_exit(int status) {
    fflush(stdout);
    exit(status);
}

void board_measure_begin(board_probe *probe, uintptr_t sp) {
    probe->sp = sp;
    probe->ticks_start = 0;
}

int board_measure_end(const board_probe *probe, uint32_t *instructions, uint32_t *stack_bytes) {
    (void)probe;
    *instructions = 0;
    *stack_bytes = 0;
    return -1;
}
