/*
 * What the firmware example needs from its board: text out, an exit status, and a probe that
 * measures one call (instructions executed, peak stack). board_cortexm.c implements it over
 * Arm semihosting on QEMU's Cortex-M boards, board_host.c on a desktop (the reference build).
 */
#ifndef BOARD_H
#define BOARD_H

#include <stddef.h>
#include <stdint.h>

/** Write a NUL-terminated string to the console (semihosting on the device). */
void board_print(const char *text);

/** Stop with an exit status (0 success); QEMU exits with 0 or 1. Never returns. */
void board_exit(int status);

/** The board's name as printed ("mps2-an386 (Cortex-M4F)", "host"). */
extern const char board_name[];

/** 1 where board_measure_end() measures (the device), 0 where it cannot (the host). */
extern const int board_measures;

/** A measurement of one call: begin just before it, end just after. */
typedef struct {
    uintptr_t sp;          /* the caller's stack pointer at begin */
    uint32_t ticks_start;  /* SysTick (counts down) */
} board_probe;

/** The current stack pointer (inline, so it is the caller's). */
static inline uintptr_t board_sp(void) {
#if defined(__arm__)
    uintptr_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
#else
    return 0;
#endif
}

/** Paint the free stack below sp and start counting instructions. */
void board_measure_begin(board_probe *probe, uintptr_t sp);

/**
 * Instructions executed since begin (QEMU -icount shift=0: one instruction per ns of
 * virtual time, read from SysTick) and the deepest stack use below the caller's sp, in
 * bytes. Returns 0 on success, -1 when not measurable (host, counter wrapped, stack
 * overflowed the painted region).
 */
int board_measure_end(const board_probe *probe, uint32_t *instructions, uint32_t *stack_bytes);

#endif /* BOARD_H */
