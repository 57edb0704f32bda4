/*
 * The board interface on a bare Cortex-M under QEMU: vector table and reset (copy .data,
 * zero .bss, turn the FPU on), Arm semihosting for the console and the exit status, SysTick
 * for counting instructions, a painted stack for its peak. No interrupts are enabled, so
 * nothing but the measured call touches the stack while it is measured.
 *
 * Boards (BOARD_* from CMakeLists.txt): mps2-an386 (Cortex-M4F, SysTick on the 25 MHz CPU
 * clock), microbit (nRF51, Cortex-M0, 16 MHz). With -icount shift=0 QEMU advances virtual
 * time by 1 ns per instruction, so one SysTick count is 1e9 / clock instructions.
 */
#include <string.h>

#include "board.h"

#if defined(BOARD_MPS2_AN386)
const char board_name[] = "mps2-an386 (Cortex-M4F)";
#define BOARD_NS_PER_TICK_X2 80u /* 2 x 40 ns at 25 MHz */
#elif defined(BOARD_MICROBIT)
const char board_name[] = "microbit (Cortex-M0)";
#define BOARD_NS_PER_TICK_X2 125u /* 2 x 62.5 ns at 16 MHz */
#else
#error "define BOARD_MPS2_AN386 or BOARD_MICROBIT"
#endif

const int board_measures = 1;

int main(void);

/* From the linker script. */
extern uint32_t _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _stack_bottom[], _stack_top[];

#define REG32(address) (*(volatile uint32_t *)(address))
#define SYST_CSR REG32(0xE000E010u) /* SysTick control and status */
#define SYST_RVR REG32(0xE000E014u) /* reload value */
#define SYST_CVR REG32(0xE000E018u) /* current value */
#define SCB_CPACR REG32(0xE000ED88u) /* coprocessor access (FPU) */
#define STACK_PAINT 0xA5A5A5A5u

/* ------------------------------------------------------------ semihosting */

enum { SYS_WRITE0 = 0x04, SYS_EXIT = 0x18 };
enum { ADP_STOPPED_APPLICATION_EXIT = 0x20026, ADP_STOPPED_RUN_TIME_ERROR = 0x20023 };

static uintptr_t semihost(uintptr_t op, uintptr_t arg) {
    register uintptr_t r0 __asm__("r0") = op;
    register uintptr_t r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

void board_print(const char *text) { (void)semihost(SYS_WRITE0, (uintptr_t)text); }

void board_exit(int status) {
    (void)semihost(SYS_EXIT, status == 0 ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR);
    for (;;) {
    }
}

/* ---------------------------------------------------------------- measure */

__attribute__((noinline)) void board_measure_begin(board_probe *probe, uintptr_t sp) {
    /* Paint from the bottom of the stack to a little below this function's own frame. */
    volatile uint32_t *word = _stack_bottom;
    const uintptr_t top = board_sp() - 64;
    while ((uintptr_t)word < top) *word++ = STACK_PAINT;
    probe->sp = sp;
    SYST_RVR = 0x00FFFFFFu; /* 24 bits: 0.67 s of virtual time at 25 MHz, before a wrap */
    SYST_CVR = 0;           /* any write clears it (and COUNTFLAG); it reloads on the next count */
    SYST_CSR = 0x5u;        /* enable, processor clock, no interrupt */
    probe->ticks_start = SYST_CVR;
}

int board_measure_end(const board_probe *probe, uint32_t *instructions, uint32_t *stack_bytes) {
    const uint32_t now = SYST_CVR;
    const uint32_t wrapped = SYST_CSR & (1u << 16); /* COUNTFLAG: it passed 0 since the start */
    SYST_CSR = 0;
    const uint32_t ticks = (probe->ticks_start - now) & 0x00FFFFFFu;
    *instructions = (uint32_t)(((uint64_t)ticks * BOARD_NS_PER_TICK_X2) / 2u);
    const uint32_t *word = _stack_bottom;
    while (word < _stack_top && *word == STACK_PAINT) word++;
    *stack_bytes = (uint32_t)(probe->sp - (uintptr_t)word);
    if (wrapped || word == _stack_bottom) return -1;
    return 0;
}

/* ------------------------------------------------------------------ reset */

void Reset_Handler(void);
static void Default_Handler(void) {
    board_print("fault: unexpected exception\n");
    board_exit(1);
}

void Reset_Handler(void) {
#if defined(__ARM_FP)
    SCB_CPACR |= 0xFu << 20; /* CP10 and CP11 full access: the FPU */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    for (uint32_t *s = _sidata, *d = _sdata; d < _edata;) *d++ = *s++;
    for (uint32_t *d = _sbss; d < _ebss;) *d++ = 0;
    board_exit(main());
}

/* Initial stack pointer, reset, and the 14 system exceptions (NMI, HardFault, ...). */
__attribute__((section(".isr_vector"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))_stack_top, Reset_Handler,   Default_Handler, Default_Handler,
    Default_Handler,            Default_Handler, Default_Handler, 0,
    0,                          0,               0,               Default_Handler,
    Default_Handler,            0,               Default_Handler, Default_Handler,
};
