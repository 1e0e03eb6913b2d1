// bxCAN driver (RM0090 32): classic CAN 2.0B, hal::CanPort and hal::RecoverableCanPort.
// - open(): initialisation mode (INRQ/INAK handshake, bounded), bit timing, filters, interrupts,
//   normal mode. TXFP = 1: the three TX mailboxes go out in request order, so frames reach the bus
//   in the order send() accepted them (the CanPort contract). ABOM = 0: the owner recovers.
// - send(): a free mailbox (TSR.TME, TSR.CODE) is loaded TDTR, TDLR, TDHR, then TIR with TXRQ
//   last. No free mailbox: would_block.
// - on_rx_interrupt() (CAN1_RX0 ISR, FMPIE0): every pending FIFO 0 message is copied into a
//   lock-free SPSC ring and released (RFOM0); receive() pops it in the main loop. FOVR0 (hardware
//   FIFO overrun) and a full ring are reported as rx_overflow events.
// - on_error_interrupt() (CAN1_SCE ISR, ERRIE with LECIE/EWGIE/EPVIE/BOFIE): last error code and
//   state changes become events.
// - Filters: one 32-bit mask-mode bank per hal::CanFilter, all to FIFO 0; up to kMaxFilters.
#pragma once

#include <cstdint>
#include <span>

#include "hal/can_port.hpp"
#include "hal/stm32f4/clock.hpp"
#include "hal/stm32f4/registers.hpp"
#include "hal/stm32f4/spsc_ring.hpp"

namespace tjc::hal::stm32f4 {

struct BxCanTiming {
  // 1 Mbit/s from APB1 = 42 MHz: 42 MHz / 3 = 14 MHz, 14 tq per bit (1 + 11 + 2), sample point
  // 85.7 % (CiA 301 recommends 87.5 %; 12/14 is the closest at 14 tq), SJW 1.
  uint32_t prescaler = 3;
  uint32_t ts1 = 11;
  uint32_t ts2 = 2;
  uint32_t sjw = 1;
};

struct BxCanConfig {
  BxCanTiming timing{};
  bool loopback = false;  // LBKM: self-test without a bus
  bool silent = false;    // SILM: listen only
  // Polls of MSR.INAK per handshake: 100,000 x ~12 cycles (clock.hpp kPollCycles*) = ~7 ms at
  // 168 MHz; leaving init mode needs 11 recessive bits on the bus (11 us at 1 Mbit/s).
  uint32_t init_budget = 100'000;
};

// The oscillator tolerance a bit timing allows (Bosch, "The configuration of the CAN bit timing",
// 1999): df <= SJW / (20 x N) for resynchronisation within a bit, and df <= min(PS1, PS2) /
// (2 (13 N - PS2)) across the 13 bits between two edges of an error frame; the smaller wins.
// bxCAN's BS1 holds PROP_SEG + PHASE_SEG1. 1 + 11 + 2, SJW 1: 3571 ppm (0.36 %).
constexpr uint32_t can_tolerance_ppm(const BxCanTiming& t) {
  const uint32_t n = 1u + t.ts1 + t.ts2;
  const uint32_t a = 1'000'000u * t.sjw / (20u * n);
  const uint32_t ps = t.ts1 < t.ts2 ? t.ts1 : t.ts2;
  const uint32_t b = 1'000'000u * ps / (2u * (13u * n - t.ts2));
  return a < b ? a : b;
}

// A bit timing for `bitrate` from the CAN kernel clock (PCLK1, RM0090 32.7.7): a whole prescaler
// (1..1024) and 8..25 quanta per bit, BS1 1..16, BS2 1..8 >= SJW, the sample point nearest 87.5 %
// (CiA 301), then the most quanta. None when the clock does not divide to the bit rate, or for a
// bit rate above classic CAN's 1 Mbit/s. 32-bit arithmetic only: no 64-bit division in the image.
struct BxCanTimingPlan {
  bool valid = false;
  BxCanTiming timing{};
  uint32_t tolerance_ppm = 0;  // can_tolerance_ppm(timing)
};
constexpr BxCanTimingPlan plan_can_timing(uint32_t pclk1_hz, uint32_t bitrate, uint32_t sjw = 1) {
  BxCanTimingPlan best;
  uint32_t best_err = ~0u;
  if (bitrate == 0 || bitrate > 1'000'000u || sjw < 1 || sjw > 4) return best;
  for (uint32_t n = 25; n >= 8; --n) {
    const uint32_t per_brp = bitrate * n;
    if (pclk1_hz % per_brp != 0) continue;
    const uint32_t brp = pclk1_hz / per_brp;
    if (brp < 1 || brp > 1024) continue;
    for (uint32_t ts2 = sjw > 1 ? sjw : 1; ts2 <= 8; ++ts2) {
      const uint32_t ts1 = n - 1 - ts2;
      if (ts1 < 1 || ts1 > 16) continue;
      // |sample point - 87.5 %| in 1/(8 n) units
      const uint32_t sp8 = 8u * (1u + ts1), target = 7u * n;
      const uint32_t err = (sp8 > target ? sp8 - target : target - sp8) * 1000u / n;
      if (err < best_err) {  // n falls: a tie keeps the larger n
        best_err = err;
        best.valid = true;
        best.timing = {brp, ts1, ts2, sjw};
      }
    }
  }
  if (best.valid) best.tolerance_ppm = can_tolerance_ppm(best.timing);
  return best;
}

// The bxCAN setting for the clock that runs (configure_clock_168mhz's result). `on_bus` false:
// the bit timing cannot be made, or the clock's tolerance (the HSI's +-1 % without a crystal) is
// outside what the timing allows; the node must then keep off the bus: it would send at the
// wrong rate, or drift out of sync and destroy the other nodes' frames with error frames.
struct BxCanClockPlan {
  bool on_bus = false;
  BxCanConfig config{};
  uint32_t needed_ppm = 0;  // the timing's tolerance, which the clock's must not exceed
  uint32_t clock_ppm = 0;
};
constexpr BxCanClockPlan plan_can_for_clock(const ClockResult& clock, uint32_t bitrate) {
  BxCanClockPlan p;
  const BxCanTimingPlan t = plan_can_timing(clock.pclk1_hz, bitrate);
  p.clock_ppm = clock.tolerance_ppm;
  if (!t.valid) return p;
  p.config.timing = t.timing;
  p.needed_ppm = t.tolerance_ppm;
  p.on_bus = clock.tolerance_ppm <= t.tolerance_ppm;
  return p;
}

template <class Can, std::size_t RxDepth = 32, std::size_t EventDepth = 8>
class BxCan {
 public:
  // Banks available to this controller (CAN1 owns 0..13 with the reset value CAN2SB = 14).
  static constexpr uint32_t kMaxFilters = 14;

  explicit BxCan(Can& can) noexcept : can_(can) {}

  CanStatus open(const BxCanConfig& c) noexcept {
    open_ = false;
    clear_bits(can_.MCR, can::kMcrSleep);
    set_bits(can_.MCR, can::kMcrInrq);
    if (!wait_bits(can_.MSR, can::kMsrInak, can::kMsrInak, c.init_budget))
      return CanStatus::io_error;
    // TXFP: chronological TX order; NART = 0 (retransmit), RFLM = 0 (newest overwrites: flagged
    // by FOVR), ABOM = 0, AWUM = 0, TTCM = 0.
    modify(can_.MCR,
           can::kMcrTxfp | can::kMcrRflm | can::kMcrNart | can::kMcrAwum | can::kMcrAbom |
               can::kMcrTtcm,
           can::kMcrTxfp);
    can_.BTR.write(can::btr(c.timing.prescaler, c.timing.ts1, c.timing.ts2, c.timing.sjw) |
                   (c.loopback ? can::kBtrLbkm : 0u) | (c.silent ? can::kBtrSilm : 0u));
    install_filters({});
    can_.IER.write(can::kIerFmpie0 | can::kIerFovie0 | can::kIerErrie | can::kIerLecie |
                   can::kIerEwgie | can::kIerEpvie | can::kIerBofie);
    clear_bits(can_.MCR, can::kMcrInrq);
    if (!wait_bits(can_.MSR, can::kMsrInak, 0, c.init_budget)) return CanStatus::io_error;
    open_ = true;
    last_state_ = state();
    return CanStatus::ok;
  }

  CanStatus send(const CanFrame& f) noexcept {
    if (!open_) return CanStatus::not_open;
    if (const CanStatus v = validate_frame(f, false); v != CanStatus::ok) return v;
    if ((can_.ESR.read() & can::kEsrBoff) != 0) return CanStatus::bus_off;
    const uint32_t tsr = can_.TSR.read();
    if ((tsr & can::kTsrTmeAll) == 0) return CanStatus::would_block;
    const uint32_t mb = (tsr & can::kTsrCodeMask) >> can::kTsrCodeShift;
    if (mb > 2) return CanStatus::io_error;
    auto& box = can_.TX[mb];
    box.TDTR.write(f.length & can::kDtrDlcMask);
    box.TDLR.write(pack(f, 0));
    box.TDHR.write(pack(f, 4));
    box.TIR.write(id_bits(f.id, f.extended) | (f.remote ? can::kIrRtr : 0u) | can::kIrTxrq);
    ++stats_.tx_frames;
    return CanStatus::ok;
  }

  CanStatus receive(CanFrame& f) noexcept {
    if (!open_) return CanStatus::not_open;
    return rx_.pop(f) ? CanStatus::ok : CanStatus::would_block;
  }

  bool set_filters(std::span<const CanFilter> filters) noexcept {
    if (filters.size() > kMaxFilters) return false;
    for (const CanFilter& f : filters) {
      if (!valid_filter(f)) return false;
    }
    install_filters(filters);
    return true;
  }

  CanBusState state() const noexcept {
    const uint32_t esr = can_.ESR.read();
    if (esr & can::kEsrBoff) return CanBusState::bus_off;
    if (esr & can::kEsrEpvf) return CanBusState::error_passive;
    if (esr & can::kEsrEwgf) return CanBusState::error_warning;
    return CanBusState::error_active;
  }
  CanErrorCounters error_counters() const noexcept {
    const uint32_t esr = can_.ESR.read();
    return {static_cast<uint16_t>((esr >> can::kEsrTecShift) & 0xFFu),
            static_cast<uint16_t>((esr >> can::kEsrRecShift) & 0xFFu)};
  }
  bool poll_event(CanEvent& e) noexcept { return events_.pop(e); }
  CanPortStats stats() const noexcept { return stats_; }
  bool fd_enabled() const noexcept { return false; }

  // Leave bus-off: a pass through initialisation mode restarts the 128 x 11 recessive-bit
  // recovery sequence (RM0090 32.7.6) and clears the counters.
  bool recover() noexcept {
    if (!open_) return false;
    if (state() != CanBusState::bus_off) return true;
    set_bits(can_.MCR, can::kMcrInrq);
    if (!wait_bits(can_.MSR, can::kMsrInak, can::kMsrInak, 100'000)) return false;
    clear_bits(can_.MCR, can::kMcrInrq);
    return wait_bits(can_.MSR, can::kMsrInak, 0, 100'000);
  }

  // CAN1_RX0 interrupt: drain FIFO 0 into the ring.
  void on_rx_interrupt(uint64_t now_us = 0) noexcept {
    for (uint32_t guard = 0; guard < 3; ++guard) {  // the FIFO holds at most 3 messages
      const uint32_t rf = can_.RF0R.read();
      if ((rf & can::kRfrFovr) != 0) {
        can_.RF0R.write(can::kRfrFovr);  // rc_w1
        push_event(
            {CanEventKind::rx_overflow, CanErrorType::none, state(), error_counters(), 1, now_us});
        ++stats_.rx_dropped;
      }
      if ((rf & can::kRfrFmpMask) == 0) break;
      const auto& box = can_.RX[0];
      CanFrame f{};
      const uint32_t rir = box.RIR.read();
      const uint32_t rdtr = box.RDTR.read();
      f.extended = (rir & can::kIrIde) != 0;
      f.id = f.extended ? (rir >> can::kIrExidShift) & kCanExtIdMax
                        : (rir >> can::kIrStidShift) & kCanStdIdMax;
      f.remote = (rir & can::kIrRtr) != 0;
      f.length = dlc_to_length(static_cast<uint8_t>(rdtr & can::kDtrDlcMask), false);
      unpack(f, 0, box.RDLR.read());
      unpack(f, 4, box.RDHR.read());
      f.timestamp_us = now_us;
      can_.RF0R.write(can::kRfrRfom);  // release the output mailbox
      if (rx_.push(f)) {
        ++stats_.rx_frames;
      } else {
        ++stats_.rx_dropped;
        push_event(
            {CanEventKind::rx_overflow, CanErrorType::none, state(), error_counters(), 1, now_us});
      }
    }
  }

  // CAN1_SCE interrupt: last error code and state changes.
  void on_error_interrupt(uint64_t now_us = 0) noexcept {
    const uint32_t esr = can_.ESR.read();
    const uint32_t lec = (esr & can::kEsrLecMask) >> can::kEsrLecShift;
    if (lec != 0 && lec != 7) {
      ++stats_.errors;
      push_event({CanEventKind::bus_error, lec_type(lec), state(), error_counters(), 1, now_us});
      can_.ESR.write(can::kEsrLecMask);  // LEC is rw: 7 = "set by software", not a real code
    }
    const CanBusState s = state();
    if (s != last_state_) {
      last_state_ = s;
      push_event({CanEventKind::state_changed, CanErrorType::none, s, error_counters(), 1, now_us});
    }
    can_.MSR.write(can::kMsrErri);  // rc_w1
  }

  // TX mailboxes whose last request ended in lost arbitration or an error (for diagnostics).
  uint32_t tx_status() const noexcept { return can_.TSR.read(); }

 private:
  static uint32_t id_bits(uint32_t id, bool extended) noexcept {
    return extended ? ((id & kCanExtIdMax) << can::kIrExidShift) | can::kIrIde
                    : (id & kCanStdIdMax) << can::kIrStidShift;
  }
  static uint32_t pack(const CanFrame& f, uint32_t first) noexcept {
    uint32_t w = 0;
    for (uint32_t i = 0; i < 4; ++i) w |= static_cast<uint32_t>(f.data[first + i]) << (8u * i);
    return w;
  }
  static void unpack(CanFrame& f, uint32_t first, uint32_t w) noexcept {
    for (uint32_t i = 0; i < 4; ++i) f.data[first + i] = static_cast<uint8_t>(w >> (8u * i));
  }
  static CanErrorType lec_type(uint32_t lec) noexcept {
    switch (lec) {
      case 1:
        return CanErrorType::stuff;
      case 2:
        return CanErrorType::form;
      case 3:
        return CanErrorType::ack;
      case 4:  // bit recessive error
      case 5:
        return CanErrorType::bit;  // bit dominant error
      case 6:
        return CanErrorType::crc;
      default:
        return CanErrorType::other;
    }
  }
  void push_event(const CanEvent& e) noexcept { (void)events_.push(e); }

  // Filter initialisation mode (FMR.FINIT): banks deactivated, rewritten, reactivated.
  void install_filters(std::span<const CanFilter> filters) noexcept {
    set_bits(can_.FMR, can::kFmrFinit);
    can_.FA1R.write(0);
    uint32_t used = 0;
    if (filters.empty()) {
      // Accept all: bank 0, mask 0 (standard and extended, data and remote).
      write_bank(0, 0, 0);
      used = 1;
    } else {
      for (const CanFilter& f : filters) {
        // IDE is always compared, so a standard filter never matches an extended frame.
        const uint32_t id = id_bits(f.id, f.extended);
        const uint32_t mask = id_bits(f.mask, f.extended) | can::kIrIde;
        write_bank(used++, id, mask);
      }
    }
    const uint32_t banks = (1u << used) - 1u;
    modify(can_.FM1R, 0x0FFF'FFFFu, 0);      // mask mode
    modify(can_.FS1R, 0x0FFF'FFFFu, banks);  // 32-bit scale
    modify(can_.FFA1R, 0x0FFF'FFFFu, 0);     // all to FIFO 0
    can_.FA1R.write(banks);
    clear_bits(can_.FMR, can::kFmrFinit);
  }
  void write_bank(uint32_t bank, uint32_t id, uint32_t mask) noexcept {
    can_.FB[bank].FR1.write(id);
    can_.FB[bank].FR2.write(mask);
  }

  Can& can_;
  bool open_ = false;
  CanBusState last_state_ = CanBusState::error_active;
  CanPortStats stats_{};
  SpscRing<CanFrame, RxDepth> rx_{};
  SpscRing<CanEvent, EventDepth> events_{};
};

}  // namespace tjc::hal::stm32f4
