#include "quadfx/drivers/stm32f4.hpp"

namespace quadfx::drivers::stm32 {

namespace {
constexpr std::uintptr_t kSr = 0x00, kDr = 0x04, kBrr = 0x08, kCr1 = 0x0C, kCr2 = 0x10, kCr3 = 0x14;
constexpr std::uint32_t kSrRxne = 1u << 5, kSrTxe = 1u << 7, kSrOre = 1u << 3;
constexpr std::uint32_t kCr1Ue = 1u << 13, kCr1Te = 1u << 3, kCr1Re = 1u << 2, kCr1Rxneie = 1u << 5;
constexpr std::uintptr_t kTimCr1 = 0x00, kTimDier = 0x0C, kTimSr = 0x10, kTimEgr = 0x14, kTimCnt = 0x24,
                         kTimPsc = 0x28, kTimArr = 0x2C;
inline void irq_off() noexcept { __asm__ volatile("cpsid i" ::: "memory"); }
inline void irq_on() noexcept { __asm__ volatile("cpsie i\n isb" ::: "memory"); }
}  // namespace

void nvic_enable(int irq, std::uint8_t priority) noexcept {
  reinterpret_cast<volatile std::uint8_t*>(0xE000E400u)[irq] = static_cast<std::uint8_t>(priority & 0xF0u);  // NVIC_IPR
  reg32(0xE000E100u + 4u * static_cast<unsigned>(irq / 32)) = 1u << (irq % 32);                        // NVIC_ISER
}

void nvic_disable(int irq) noexcept {
  reg32(0xE000E180u + 4u * static_cast<unsigned>(irq / 32)) = 1u << (irq % 32);  // NVIC_ICER
  __asm__ volatile("dsb\n isb" ::: "memory");
}

void pendsv_set_lowest_priority() noexcept {
  reinterpret_cast<volatile std::uint8_t*>(0xE000ED22u)[0] = 0xF0u;  // SHPR3 byte 2: PendSV
}

void systick_start_periodic(std::uint32_t reload, std::uint8_t priority) noexcept {
  reg32(0xE000E010u) = 0;                                                   // SYST_CSR: off
  reinterpret_cast<volatile std::uint8_t*>(0xE000ED23u)[0] = priority & 0xF0u;  // SHPR3: SysTick
  reg32(0xE000E014u) = (reload - 1u) & 0x00FFFFFFu;                       // SYST_RVR
  reg32(0xE000E018u) = 0;                                                   // SYST_CVR
  reg32(0xE000E010u) = 0x7u;  // processor clock, TICKINT, ENABLE
}

void systick_restart(std::uint32_t reload) noexcept {
  reg32(0xE000E014u) = (reload - 1u) & 0x00FFFFFFu;
  reg32(0xE000E018u) = 0;  // any write clears the count: the next interrupt `reload` from now
}

void systick_stop() noexcept {
  reg32(0xE000E010u) = 0;
  reg32(0xE000ED04u) = 1u << 25;  // ICSR.PENDSTCLR
}

// ---- USART

void Usart::init(std::uint32_t pclk_hz, std::uint32_t baud) noexcept {
  // Never disabled on the way (a second init keeps receiving: QEMU's model drops the bytes
  // that arrive while UE or RE is clear).
  reg(kCr2) = 0;
  reg(kCr3) = 0;
  reg(kBrr) = baud ? (pclk_hz + baud / 2u) / baud : 16u;  // 16x oversampling: BRR = pclk / baud
  reg(kCr1) = kCr1Ue | kCr1Te | kCr1Re | (reg(kCr1) & kCr1Rxneie);
}

void Usart::write_byte(std::uint8_t b) noexcept {
  while (!(reg(kSr) & kSrTxe)) {
  }
  reg(kDr) = b;
}

void Usart::write(const std::uint8_t* data, std::size_t size) noexcept {
  for (std::size_t i = 0; i < size; ++i) write_byte(data[i]);
}

void Usart::enable_rx_irq(int irq, std::uint8_t priority) noexcept {
  irq_off();
  reg(kCr1) = reg(kCr1) | kCr1Rxneie;
  nvic_enable(irq, priority);
  take_waiting();  // a byte that arrived before the enable raised no interrupt
  irq_on();
}

void Usart::take_waiting() noexcept {
  for (;;) {
    const std::uint32_t sr = reg(kSr);
    if (sr & kSrOre) ++rx_overruns_;  // cleared by the DR read below
    if (!(sr & kSrRxne)) return;
    ring_.push(static_cast<std::uint8_t>(reg(kDr) & 0xFFu));
  }
}

void Usart::on_irq() noexcept { take_waiting(); }

std::size_t Usart::ring_read(std::uint8_t* out, std::size_t capacity) noexcept { return ring_.read(out, capacity); }

void Usart::wait_for_delimiter() noexcept {
  for (;;) {
    irq_off();  // an interrupt between the check and WFI still wakes it (WFI wakes on pending)
    const bool ready = ring_.frame_ready();
    if (!ready) {
      if (reg(kSr) & kSrRxne) take_waiting();
      else __asm__ volatile("dsb\n wfi" ::: "memory");
    }
    irq_on();
    if (ready) return;
  }
}

// ---- timer

void Timer::start_periodic(std::uint32_t psc, std::uint32_t arr, int irq, std::uint8_t priority) noexcept {
  reg(kTimCr1) = 0;
  reg(kTimPsc) = psc;
  reg(kTimArr) = arr;
  reg(kTimCnt) = 0;
  reg(kTimEgr) = 1u;  // UG: load PSC and ARR now
  reg(kTimSr) = 0;
  reg(kTimDier) = 1u;  // UIE
  nvic_enable(irq, priority);
  reg(kTimCr1) = 1u;   // CEN
  reg(kTimArr) = arr;  // (QEMU 7.2 arms its alarm on an ARR write with the counter enabled)
}

void Timer::start_counter(std::uint32_t psc) noexcept {
  reg(kTimCr1) = 0;
  reg(kTimDier) = 0;
  reg(kTimPsc) = psc;
  reg(kTimArr) = 0xFFFFFFFFu;
  reg(kTimEgr) = 1u;
  reg(kTimCnt) = 0;
  reg(kTimCr1) = 1u;
}

void Timer::stop() noexcept {
  reg(kTimCr1) = 0;
  reg(kTimDier) = 0;
  reg(kTimSr) = 0;
}

bool Timer::acknowledge() noexcept {
  const bool update = (reg(kTimSr) & 1u) != 0;
  reg(kTimSr) = 0;
  return update;
}

}  // namespace quadfx::drivers::stm32
