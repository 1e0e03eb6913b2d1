// Independent watchdog (RM0090 19) and the USART debug console (RM0090 30).
#pragma once

#include <cstdint>
#include <string_view>

#include "hal/stm32f4/registers.hpp"

namespace tjc::hal::stm32f4 {

// IWDG on the ~32 kHz LSI. timeout = 4 * 2^prescaler_code * (reload + 1) / 32 kHz; the default
// (code 0: /4, reload 799) is 100 ms. Once started it cannot be stopped (hardware rule), but its
// timeout can be changed while it runs (set_timeout): the board widens it around a flash erase.
// The LSI is 17..47 kHz over temperature and parts (DS8626), so a timeout is only nominal.
template <class Iwdg>
class Watchdog {
 public:
  explicit Watchdog(Iwdg& w) noexcept : w_(w) {}
  bool start(uint32_t prescaler_code = 0, uint32_t reload = 799) noexcept {
    w_.KR.write(iwdg::kKeyStart);  // starts the LSI and the counter
    return load(prescaler_code, reload);
  }
  // A new timeout for the running watchdog, counting from now. Feeds first, so the update
  // (a few LSI periods per register) has a whole old period. False if PVU/RVU never clear: the
  // old timeout may then still be the one in force.
  bool set_timeout(uint32_t prescaler_code, uint32_t reload) noexcept {
    w_.KR.write(iwdg::kKeyReload);
    return load(prescaler_code, reload);
  }
  void feed() noexcept { w_.KR.write(iwdg::kKeyReload); }

  // Nominal timeout in ms at 32 kHz.
  static constexpr uint32_t nominal_timeout_ms(uint32_t prescaler_code, uint32_t reload) noexcept {
    return static_cast<uint32_t>((uint64_t{4} << (prescaler_code & 0x7u)) *
                                 ((reload & 0xFFFu) + 1u) / 32u);
  }

 private:
  // PR and RLR are writable after the unlock key, and only while no update of them is in
  // flight (RM0090 19.4.3/19.4.4: PVU/RVU, up to 5 LSI periods /prescaler: < 1 ms); the reload
  // key then loads the new RLR and locks. Each wait's bound, for a flag that never clears:
  // 100,000 polls x 7..14 cycles = 4..8 ms at 168 MHz, 44..88 ms on the 16 MHz HSI (where a
  // stuck flag can outlast the running 100 ms timeout at the fastest LSI, 68 ms: a reset).
  bool load(uint32_t prescaler_code, uint32_t reload) noexcept {
    w_.KR.write(iwdg::kKeyUnlock);
    if (!wait_bits(w_.SR, iwdg::kSrPvu | iwdg::kSrRvu, 0, 100'000)) return false;
    w_.PR.write(prescaler_code & 0x7u);
    w_.RLR.write(reload & 0xFFFu);
    const bool ok = wait_bits(w_.SR, iwdg::kSrPvu | iwdg::kSrRvu, 0, 100'000);
    w_.KR.write(iwdg::kKeyReload);
    return ok;
  }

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
