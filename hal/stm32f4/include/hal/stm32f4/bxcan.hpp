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
  bool loopback = false;           // LBKM: self-test without a bus
  bool silent = false;             // SILM: listen only
  uint32_t init_budget = 100'000;  // polls of MSR.INAK (~11 recessive bits are needed on the bus)
};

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
