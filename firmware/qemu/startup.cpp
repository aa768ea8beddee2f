// Cortex-M4 startup for QEMU mps2-an386: vector table, .data/.bss set-up,
// FPU enable, static constructors, then firmware_main(). ARMv7-M Architecture
// Reference Manual B1.5 (exception model) and B3.2 (system control space).
#include <stdint.h>

extern "C" {
extern uint32_t _estack, _sidata, _sdata, _edata, _sbss, _ebss;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
[[noreturn]] void firmware_main();
[[noreturn]] void Reset_Handler();
void Default_Handler();
void SysTick_Handler();
}

extern "C" void Default_Handler() {
  for (;;) {}
}

extern "C" [[noreturn]] void Reset_Handler() {
  uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // CPACR (0xE000ED88): full access to CP10/CP11, the FPU.
  *reinterpret_cast<volatile uint32_t*>(0xE000ED88u) |= 0xFu << 20;
  __asm volatile("dsb\n isb");
  for (void (**ctor)() = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();
  firmware_main();
}

// A pure virtual call is a bug; stop here rather than run on.
extern "C" void __cxa_pure_virtual() {
  for (;;) {}
}

using Handler = void (*)();
// 16 system exceptions; the external interrupts are not used.
extern "C" __attribute__((section(".isr_vector"), used)) const Handler g_vectors[16] = {
    reinterpret_cast<Handler>(&_estack),
    Reset_Handler,
    Default_Handler,  // NMI
    Default_Handler,  // HardFault
    Default_Handler,  // MemManage
    Default_Handler,  // BusFault
    Default_Handler,  // UsageFault
    nullptr,
    nullptr,
    nullptr,
    nullptr,
    Default_Handler,  // SVCall
    Default_Handler,  // DebugMon
    nullptr,
    Default_Handler,  // PendSV
    SysTick_Handler,
};
