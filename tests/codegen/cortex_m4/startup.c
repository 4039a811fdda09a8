/* Bare-metal start-up for the Cortex-M4F of QEMU's mps2-an386 board (tests/codegen: the generated
   controller run under emulation). No C library: the program prints with semihost_write0() and
   ends through semihost_exit() (ARM semihosting, `bkpt 0xAB`), which also ends QEMU. */
#include <stdint.h>

extern int main(void);
extern uint32_t __stack_top, __data_load, __data_start, __data_end, __bss_start, __bss_end;

static int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

/* SYS_WRITE0: a zero-terminated string to the debugger's console. */
void semihost_write0(const char* text) { semihost(0x04, text); }

/* SYS_EXIT: ADP_Stopped_ApplicationExit (QEMU exits with status 0) or ADP_Stopped_RunTimeErrorUnknown
   (status 1). */
void semihost_exit(int failed) {
  semihost(0x18, (const void*)(uintptr_t)(failed ? 0x20023u : 0x20026u));
  for (;;) {
  }
}

static void fault(void) {
  semihost_write0("fault\n");
  semihost_exit(1);
}

void reset(void) {
  uint32_t* dst;
  const uint32_t* src;
  /* Full access to the FPU (CP10 and CP11 in CPACR) before any floating-point instruction. */
  *(volatile uint32_t*)0xE000ED88u |= 0xFu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");
  for (src = &__data_load, dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (dst = &__bss_start; dst < &__bss_end;) *dst++ = 0;
  semihost_exit(main() != 0);
}

/* Initial stack pointer, reset, then NMI, HardFault, MemManage, BusFault, UsageFault, four reserved,
   SVCall, DebugMonitor, reserved, PendSV, SysTick. */
__attribute__((section(".vectors"), used)) static const uintptr_t vectors[16] = {(uintptr_t)&__stack_top,
                                                                                 (uintptr_t)reset,
                                                                                 (uintptr_t)fault,
                                                                                 (uintptr_t)fault,
                                                                                 (uintptr_t)fault,
                                                                                 (uintptr_t)fault,
                                                                                 (uintptr_t)fault,
                                                                                 0,
                                                                                 0,
                                                                                 0,
                                                                                 0,
                                                                                 (uintptr_t)fault,
                                                                                 (uintptr_t)fault,
                                                                                 0,
                                                                                 (uintptr_t)fault,
                                                                                 (uintptr_t)fault};
