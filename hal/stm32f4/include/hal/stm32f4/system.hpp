// Independent watchdog (RM0090 19) and the USART debug console (RM0090 30).
#pragma once

#include <cstdint>
#include <string_view>

#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

// IWDG on the ~32 kHz LSI. timeout = 4 * 2^prescaler_code * (reload + 1) / 32 kHz; the default
// (code 0: /4, reload 799) is 100 ms. Once started it cannot be stopped (hardware rule).
template <class Iwdg>
class Watchdog {
 public:
  explicit Watchdog(Iwdg& w) noexcept : w_(w) {}
  bool start(uint32_t prescaler_code = 0, uint32_t reload = 799) noexcept {
    w_.KR.write(iwdg::kKeyStart);   // starts the LSI and the counter
    w_.KR.write(iwdg::kKeyUnlock);  // PR and RLR writable
    if (!wait_bits(w_.SR, iwdg::kSrPvu | iwdg::kSrRvu, 0, 100'000)) return false;
    w_.PR.write(prescaler_code & 0x7u);
    w_.RLR.write(reload & 0xFFFu);
    const bool ok = wait_bits(w_.SR, iwdg::kSrPvu | iwdg::kSrRvu, 0, 100'000);
    w_.KR.write(iwdg::kKeyReload);
    return ok;
  }
  void feed() noexcept { w_.KR.write(iwdg::kKeyReload); }

 private:
  Iwdg& w_;
};

// Polled transmitter, 8N1. Each byte waits for TXE with a bound, so a dead UART cannot hang.
template <class Usart>
class DebugUart {
 public:
  explicit DebugUart(Usart& u) noexcept : u_(u) {}
  void init(uint32_t pclk_hz, uint32_t baud) noexcept {
    u_.CR1.write(0);
    u_.BRR.write((pclk_hz + baud / 2u) / baud);  // oversampling by 16: mantissa.fraction
    u_.CR2.write(0);
    u_.CR3.write(0);
    u_.CR1.write(usart::kCr1Ue | usart::kCr1Te);
  }
  void put(char c) noexcept {
    (void)wait_bits(u_.SR, usart::kSrTxe, usart::kSrTxe, 100'000);
    u_.DR.write(static_cast<uint8_t>(c));
  }
  void write(std::string_view s) noexcept {
    for (char c : s) put(c);
  }

 private:
  Usart& u_;
};

}  // namespace tjc::hal::stm32f4
