// Cortex-M startup for the QEMU MPS2 boards and the stm32f405: vector table, reset handler, fault handlers.
// Reset: copy .data from flash, zero .bss, board_init() (enables the FPU first), run the
// constructors (.init_array), call main(), exit with its status through semihosting.
#include <cstdint>

#include "quadfx/hal/board.hpp"
#include "semihost.hpp"

extern "C" {
// From the linker script (firmware/boards/common/mps2.ld).
extern std::uint32_t __data_load__[], __data_start__[], __data_end__[];
extern std::uint32_t __bss_start__[], __bss_end__[];
extern std::uint32_t __stack_top__[];
extern void (*__preinit_array_start[])();
extern void (*__preinit_array_end[])();
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();

// The application's main(), called through another name: ISO C++ forbids calling main itself.
int quadfx_application_main() __asm__("main");
void Reset_Handler() noexcept;
void Default_Handler() noexcept;
void HardFault_Handler() noexcept;
void MemManage_Handler() noexcept;
void BusFault_Handler() noexcept;
void UsageFault_Handler() noexcept;
// Weak so a driver (e.g. the UART of the serial link) can provide its own.
void NMI_Handler() noexcept __attribute__((weak, alias("Default_Handler")));
void SVC_Handler() noexcept __attribute__((weak, alias("Default_Handler")));
void DebugMon_Handler() noexcept __attribute__((weak, alias("Default_Handler")));
void PendSV_Handler() noexcept __attribute__((weak, alias("Default_Handler")));
void SysTick_Handler() noexcept __attribute__((weak, alias("Default_Handler")));
void quadfx_irq_handler() noexcept __attribute__((weak, alias("Default_Handler")));

// C++ runtime hooks a no-heap, no-exception image still needs.
void* __dso_handle = nullptr;
int __cxa_atexit(void (*)(void*), void*, void*) { return 0; }  // static objects live forever
void __cxa_pure_virtual() { quadfx::hal::log_write("pure virtual call\n"); quadfx::hal::exit(4); }
}

namespace {
using Vector = void (*)();
// External interrupts in the vector table: the MPS2 CMSDK peripherals use the first 32; a
// board with more sets QUADFX_NUM_IRQ (stm32f405: 82). Every one goes to the one weak
// quadfx_irq_handler, which reads IPSR - 16 for the number when it serves several.
#ifndef QUADFX_NUM_IRQ
#define QUADFX_NUM_IRQ 32
#endif
constexpr int kNumIrq = QUADFX_NUM_IRQ;
}  // namespace

#define QFX_IRQ2 quadfx_irq_handler, quadfx_irq_handler
#define QFX_IRQ8 QFX_IRQ2, QFX_IRQ2, QFX_IRQ2, QFX_IRQ2
#define QFX_IRQ32 QFX_IRQ8, QFX_IRQ8, QFX_IRQ8, QFX_IRQ8

extern "C" __attribute__((section(".isr_vector"), used))
const Vector quadfx_vector_table[16 + kNumIrq] = {
    reinterpret_cast<Vector>(__stack_top__),
    Reset_Handler,
    NMI_Handler,
    HardFault_Handler,
    MemManage_Handler,
    BusFault_Handler,
    UsageFault_Handler,
    nullptr, nullptr, nullptr, nullptr,
    SVC_Handler,
    DebugMon_Handler,
    nullptr,
    PendSV_Handler,
    SysTick_Handler,
    // external interrupts: all routed to one weak handler
    QFX_IRQ32,
#if QUADFX_NUM_IRQ == 82
    QFX_IRQ32, QFX_IRQ8, QFX_IRQ8, QFX_IRQ2,
#elif QUADFX_NUM_IRQ != 32
#error "QUADFX_NUM_IRQ: 32 or 82"
#endif
};
static_assert(sizeof quadfx_vector_table / sizeof quadfx_vector_table[0] == 16 + kNumIrq,
              "vector table: 16 system entries and kNumIrq interrupts");

extern "C" void Reset_Handler() noexcept {
  // Enable the FPU (CP10, CP11 full access) before any code that may use VFP registers.
  volatile std::uint32_t& cpacr = *reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  cpacr = cpacr | (0xFu << 20);
  __asm__ volatile("dsb\n isb" ::: "memory");

  for (std::uint32_t *src = __data_load__, *dst = __data_start__; dst < __data_end__;) *dst++ = *src++;
  for (std::uint32_t* dst = __bss_start__; dst < __bss_end__;) *dst++ = 0;

  quadfx::hal::board_init();
  for (auto** f = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (auto** f = __init_array_start; f < __init_array_end; ++f) (*f)();
  const int status = quadfx_application_main();
  quadfx::hal::exit(status);
}

namespace {
[[noreturn]] void fault(const char* what, const std::uint32_t* frame) {
  volatile std::uint32_t* scb = reinterpret_cast<volatile std::uint32_t*>(0xE000ED00u);
  quadfx::hal::log_printf(
      "\n*** %s: pc=0x%08x lr=0x%08x r0=0x%08x r1=0x%08x r2=0x%08x r3=0x%08x r12=0x%08x "
      "xpsr=0x%08x CFSR=0x%08x HFSR=0x%08x MMFAR=0x%08x BFAR=0x%08x\n",
      what, static_cast<unsigned>(frame[6]), static_cast<unsigned>(frame[5]),
      static_cast<unsigned>(frame[0]), static_cast<unsigned>(frame[1]),
      static_cast<unsigned>(frame[2]), static_cast<unsigned>(frame[3]),
      static_cast<unsigned>(frame[4]), static_cast<unsigned>(frame[7]),
      static_cast<unsigned>(scb[0x28 / 4]), static_cast<unsigned>(scb[0x2C / 4]),
      static_cast<unsigned>(scb[0x34 / 4]), static_cast<unsigned>(scb[0x38 / 4]));
  quadfx::hal::exit(3);
}
}  // namespace

// Each fault handler picks the stack the exception frame was pushed on and reports it.
#define QUADFX_FAULT_HANDLER(name, text)                                   \
  extern "C" __attribute__((naked)) void name() noexcept {                          \
    __asm__ volatile(                                                      \
        "tst lr, #4\n"                                                     \
        "ite eq\n"                                                         \
        "mrseq r1, msp\n"                                                  \
        "mrsne r1, psp\n"                                                  \
        "movs r0, #" #text "\n"                                            \
        "b quadfx_fault_report\n");                                        \
  }

extern "C" [[noreturn]] void quadfx_fault_report(int kind, const std::uint32_t* frame) {
  static const char* const kNames[] = {"HardFault", "MemManage", "BusFault", "UsageFault",
                                       "unexpected interrupt"};
  fault(kNames[kind < 0 || kind > 4 ? 4 : kind], frame);
}

QUADFX_FAULT_HANDLER(HardFault_Handler, 0)
QUADFX_FAULT_HANDLER(MemManage_Handler, 1)
QUADFX_FAULT_HANDLER(BusFault_Handler, 2)
QUADFX_FAULT_HANDLER(UsageFault_Handler, 3)
QUADFX_FAULT_HANDLER(Default_Handler, 4)
