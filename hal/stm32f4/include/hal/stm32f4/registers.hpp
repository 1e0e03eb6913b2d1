// STM32F405/407 register blocks and bit fields, from the reference manual RM0090 (rev. 19):
// section numbers in the comments. Each block is a template over the register type R (MmioReg on
// the MCU, a recording fake in host tests) so the layout is written once; the offsets are checked
// against the manual's register maps below.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hal/stm32f4/reg.hpp"

namespace tjc::hal::stm32f4 {

// ---- Base addresses (RM0090 2.3, table 1) -------------------------------------------------------
namespace addr {
inline constexpr uintptr_t kTim2 = 0x4000'0000, kTim3 = 0x4000'0400, kTim4 = 0x4000'0800,
                           kTim5 = 0x4000'0C00;
inline constexpr uintptr_t kIwdg = 0x4000'3000, kSpi2 = 0x4000'3800, kSpi3 = 0x4000'3C00;
inline constexpr uintptr_t kUsart2 = 0x4000'4400, kCan1 = 0x4000'6400, kCan2 = 0x4000'6800;
inline constexpr uintptr_t kPwr = 0x4000'7000;
inline constexpr uintptr_t kTim1 = 0x4001'0000, kTim8 = 0x4001'0400, kUsart1 = 0x4001'1000;
inline constexpr uintptr_t kAdc1 = 0x4001'2000, kAdcCommon = 0x4001'2300, kSpi1 = 0x4001'3000;
inline constexpr uintptr_t kGpioA = 0x4002'0000, kGpioB = 0x4002'0400, kGpioC = 0x4002'0800,
                           kGpioD = 0x4002'0C00;
inline constexpr uintptr_t kRcc = 0x4002'3800, kFlash = 0x4002'3C00;
inline constexpr uintptr_t kFlashBase = 0x0800'0000;
inline constexpr uintptr_t kDbgmcu = 0xE004'2000;
}  // namespace addr

// ---- RCC (RM0090 7.3) ---------------------------------------------------------------------------
template <class R>
struct RccBlock {
  R CR;         // 0x00
  R PLLCFGR;    // 0x04
  R CFGR;       // 0x08
  R CIR;        // 0x0C
  R AHB1RSTR;   // 0x10
  R AHB2RSTR;   // 0x14
  R AHB3RSTR;   // 0x18
  R reserved0;  // 0x1C
  R APB1RSTR;   // 0x20
  R APB2RSTR;   // 0x24
  R reserved1[2];
  R AHB1ENR;  // 0x30
  R AHB2ENR;  // 0x34
  R AHB3ENR;  // 0x38
  R reserved2;
  R APB1ENR;  // 0x40
  R APB2ENR;  // 0x44
  R reserved3[2];
  R AHB1LPENR;  // 0x50
  R AHB2LPENR;
  R AHB3LPENR;
  R reserved4;
  R APB1LPENR;  // 0x60
  R APB2LPENR;
  R reserved5[2];
  R BDCR;  // 0x70
  R CSR;   // 0x74
  R reserved6[2];
  R SSCGR;       // 0x80
  R PLLI2SCFGR;  // 0x84
};
namespace rcc {
inline constexpr uint32_t kCrHsiOn = 1u << 0, kCrHsiRdy = 1u << 1, kCrHseOn = 1u << 16,
                          kCrHseRdy = 1u << 17, kCrHseByp = 1u << 18, kCrCssOn = 1u << 19,
                          kCrPllOn = 1u << 24, kCrPllRdy = 1u << 25;
inline constexpr uint32_t kPllcfgrSrcHse = 1u << 22;
// CIR: the clock security system's flag (HSE failure, NMI) and its clear bit
inline constexpr uint32_t kCirCssf = 1u << 7, kCirCssc = 1u << 23;
constexpr uint32_t pllcfgr(uint32_t m, uint32_t n, uint32_t p, uint32_t q) {
  return (m & 0x3Fu) | ((n & 0x1FFu) << 6) | ((((p / 2u) - 1u) & 0x3u) << 16) | ((q & 0xFu) << 24);
}
inline constexpr uint32_t kCfgrSwMask = 0x3u, kCfgrSwHsi = 0x0u, kCfgrSwHse = 0x1u,
                          kCfgrSwPll = 0x2u;
inline constexpr uint32_t kCfgrSwsMask = 0x3u << 2, kCfgrSwsHsi = 0x0u << 2,
                          kCfgrSwsHse = 0x1u << 2, kCfgrSwsPll = 0x2u << 2;
inline constexpr uint32_t kCfgrHpreMask = 0xFu << 4;    // AHB prescaler, 0 = /1
inline constexpr uint32_t kCfgrPpre1Mask = 0x7u << 10;  // APB1
inline constexpr uint32_t kCfgrPpre1Div4 = 0x5u << 10;  // 168 / 4 = 42 MHz (max 42)
inline constexpr uint32_t kCfgrPpre2Mask = 0x7u << 13;  // APB2
inline constexpr uint32_t kCfgrPpre2Div2 = 0x4u << 13;  // 168 / 2 = 84 MHz (max 84)
// AHB1ENR
inline constexpr uint32_t kAhb1GpioA = 1u << 0, kAhb1GpioB = 1u << 1, kAhb1GpioC = 1u << 2,
                          kAhb1GpioD = 1u << 3, kAhb1CcmRam = 1u << 20;
// APB1ENR
inline constexpr uint32_t kApb1Tim2 = 1u << 0, kApb1Tim3 = 1u << 1, kApb1Tim4 = 1u << 2,
                          kApb1Tim5 = 1u << 3, kApb1Spi2 = 1u << 14, kApb1Usart2 = 1u << 17,
                          kApb1Can1 = 1u << 25, kApb1Can2 = 1u << 26, kApb1Pwr = 1u << 28;
// APB2ENR
inline constexpr uint32_t kApb2Tim1 = 1u << 0, kApb2Tim8 = 1u << 1, kApb2Usart1 = 1u << 4,
                          kApb2Adc1 = 1u << 8, kApb2Spi1 = 1u << 12, kApb2Syscfg = 1u << 14;
// CSR: reset flags (RMVF clears them)
inline constexpr uint32_t kCsrLsiOn = 1u << 0, kCsrLsiRdy = 1u << 1, kCsrRmvf = 1u << 24,
                          kCsrBorRstf = 1u << 25, kCsrPinRstf = 1u << 26, kCsrPorRstf = 1u << 27,
                          kCsrSftRstf = 1u << 28, kCsrIwdgRstf = 1u << 29, kCsrWwdgRstf = 1u << 30,
                          kCsrLpwrRstf = 1u << 31;
}  // namespace rcc

// ---- PWR (RM0090 5.4) ---------------------------------------------------------------------------
template <class R>
struct PwrBlock {
  R CR;   // 0x00
  R CSR;  // 0x04
};
namespace pwr {
inline constexpr uint32_t kCrVos = 1u << 14;  // regulator scale 1 (needed for 168 MHz)
}

// ---- FLASH interface (RM0090 3.9) ---------------------------------------------------------------
template <class R>
struct FlashBlock {
  R ACR;      // 0x00
  R KEYR;     // 0x04
  R OPTKEYR;  // 0x08
  R SR;       // 0x0C
  R CR;       // 0x10
  R OPTCR;    // 0x14
};
namespace flash {
inline constexpr uint32_t kAcrLatencyMask = 0x7u, kAcrPrften = 1u << 8, kAcrIcen = 1u << 9,
                          kAcrDcen = 1u << 10, kAcrIcrst = 1u << 11, kAcrDcrst = 1u << 12;
inline constexpr uint32_t kKey1 = 0x4567'0123, kKey2 = 0xCDEF'89AB;
inline constexpr uint32_t kSrEop = 1u << 0, kSrOperr = 1u << 1, kSrWrperr = 1u << 4,
                          kSrPgaerr = 1u << 5, kSrPgperr = 1u << 6, kSrPgserr = 1u << 7,
                          kSrBsy = 1u << 16;
inline constexpr uint32_t kSrErrors = kSrOperr | kSrWrperr | kSrPgaerr | kSrPgperr | kSrPgserr;
inline constexpr uint32_t kCrPg = 1u << 0, kCrSer = 1u << 1, kCrMer = 1u << 2, kCrSnbShift = 3,
                          kCrSnbMask = 0xFu << 3, kCrPsizeMask = 0x3u << 8, kCrPsizeX32 = 0x2u << 8,
                          kCrStrt = 1u << 16, kCrLock = 1u << 31;
// OPTCR (RM0090 3.9.8; reset value 0x0FFFAAED as shipped): BOR_LEV 00 = level 3 (2.70 V), 11 =
// off (POR/PDR at 1.8 V only).
inline constexpr uint32_t kOptKey1 = 0x0819'2A3B, kOptKey2 = 0x4C5D'6E7F;
inline constexpr uint32_t kOptcrOptlock = 1u << 0, kOptcrOptstrt = 1u << 1,
                          kOptcrBorLevMask = 0x3u << 2, kOptcrBorLevel3 = 0x0u << 2,
                          kOptcrBorOff = 0x3u << 2;
}  // namespace flash

// ---- GPIO (RM0090 8.4) --------------------------------------------------------------------------
template <class R>
struct GpioBlock {
  R MODER;    // 0x00
  R OTYPER;   // 0x04
  R OSPEEDR;  // 0x08
  R PUPDR;    // 0x0C
  R IDR;      // 0x10
  R ODR;      // 0x14
  R BSRR;     // 0x18
  R LCKR;     // 0x1C
  R AFR[2];   // 0x20, 0x24
};
namespace gpio {
enum class Mode : uint32_t { input = 0, output = 1, alternate = 2, analog = 3 };
enum class Pull : uint32_t { none = 0, up = 1, down = 2 };  // PUPDR
}  // namespace gpio

// ---- Timers TIM1..TIM5, TIM8 (RM0090 17.4, 18.4) ------------------------------------------------
template <class R>
struct TimBlock {
  R CR1;    // 0x00
  R CR2;    // 0x04
  R SMCR;   // 0x08
  R DIER;   // 0x0C
  R SR;     // 0x10
  R EGR;    // 0x14
  R CCMR1;  // 0x18
  R CCMR2;  // 0x1C
  R CCER;   // 0x20
  R CNT;    // 0x24
  R PSC;    // 0x28
  R ARR;    // 0x2C
  R RCR;    // 0x30 (TIM1/TIM8 only)
  R CCR1;   // 0x34
  R CCR2;   // 0x38
  R CCR3;   // 0x3C
  R CCR4;   // 0x40
  R BDTR;   // 0x44 (TIM1/TIM8 only)
  R DCR;    // 0x48
  R DMAR;   // 0x4C
};
namespace tim {
inline constexpr uint32_t kCr1Cen = 1u << 0, kCr1Udis = 1u << 1, kCr1Urs = 1u << 2,
                          kCr1Dir = 1u << 4, kCr1CmsCenter1 = 1u << 5, kCr1Arpe = 1u << 7;
inline constexpr uint32_t kCr2MmsUpdate = 0x2u << 4;        // TRGO on update
inline constexpr uint32_t kCr2MmsComparePulse = 0x3u << 4;  // TRGO pulse on each CC1 match
inline constexpr uint32_t kSmcrSmsEncoder3 = 0x3u;          // count on TI1 and TI2 edges (x4)
inline constexpr uint32_t kDierUie = 1u << 0;
inline constexpr uint32_t kSrUif = 1u << 0;
inline constexpr uint32_t kEgrUg = 1u << 0;
// CCMR1/2 input: CCxS = 01 (ICx on TIx), ICxF filter
inline constexpr uint32_t kCcmr1Cc1sTi1 = 0x1u << 0, kCcmr1Cc2sTi2 = 0x1u << 8;
constexpr uint32_t ccmr1_ic_filters(uint32_t f) {
  return ((f & 0xFu) << 4) | ((f & 0xFu) << 12);
}
// CCMR output: OCxM = 110 (PWM mode 1), OCxPE preload
inline constexpr uint32_t kCcmrOc1Pwm1 = 0x6u << 4, kCcmrOc1Pe = 1u << 3, kCcmrOc2Pwm1 = 0x6u << 12,
                          kCcmrOc2Pe = 1u << 11;
inline constexpr uint32_t kCcerCc1e = 1u << 0, kCcerCc1p = 1u << 1, kCcerCc1ne = 1u << 2,
                          kCcerCc2e = 1u << 4, kCcerCc2p = 1u << 5, kCcerCc2ne = 1u << 6,
                          kCcerCc3e = 1u << 8, kCcerCc3ne = 1u << 10;
inline constexpr uint32_t kBdtrMoe = 1u << 15, kBdtrDtgMask = 0xFFu;
}  // namespace tim

// ---- SPI (RM0090 28.5) --------------------------------------------------------------------------
template <class R>
struct SpiBlock {
  R CR1;      // 0x00
  R CR2;      // 0x04
  R SR;       // 0x08
  R DR;       // 0x0C
  R CRCPR;    // 0x10
  R RXCRCR;   // 0x14
  R TXCRCR;   // 0x18
  R I2SCFGR;  // 0x1C
  R I2SPR;    // 0x20
};
namespace spi {
inline constexpr uint32_t kCr1Cpha = 1u << 0, kCr1Cpol = 1u << 1, kCr1Mstr = 1u << 2,
                          kCr1BrShift = 3, kCr1Spe = 1u << 6, kCr1Ssi = 1u << 8, kCr1Ssm = 1u << 9,
                          kCr1Dff16 = 1u << 11;
inline constexpr uint32_t kSrRxne = 1u << 0, kSrTxe = 1u << 1, kSrOvr = 1u << 6, kSrBsy = 1u << 7;
}  // namespace spi

// ---- ADC (RM0090 13.13) -------------------------------------------------------------------------
template <class R>
struct AdcBlock {
  R SR;       // 0x00
  R CR1;      // 0x04
  R CR2;      // 0x08
  R SMPR1;    // 0x0C
  R SMPR2;    // 0x10
  R JOFR[4];  // 0x14..0x20
  R HTR;      // 0x24
  R LTR;      // 0x28
  R SQR1;     // 0x2C
  R SQR2;     // 0x30
  R SQR3;     // 0x34
  R JSQR;     // 0x38
  R JDR[4];   // 0x3C..0x48
  R DR;       // 0x4C
};
template <class R>
struct AdcCommonBlock {
  R CSR;  // 0x00
  R CCR;  // 0x04
  R CDR;  // 0x08
};
namespace adc {
inline constexpr uint32_t kSrEoc = 1u << 1, kSrOvr = 1u << 5;
inline constexpr uint32_t kCr2Adon = 1u << 0, kCr2Eocs = 1u << 10, kCr2Swstart = 1u << 30;
// Regular group external trigger (RM0090 13.13.3): EXTEN = 01 (rising edge), EXTSEL[27:24].
inline constexpr uint32_t kCr2ExtenRising = 0x1u << 28, kCr2ExtselShift = 24;
inline constexpr uint32_t kExtselTim3Trgo = 0x8u;
inline constexpr uint32_t kCcrAdcpreDiv4 = 0x1u << 16;  // PCLK2 84 MHz / 4 = 21 MHz (max 36)
}  // namespace adc

// ---- bxCAN (RM0090 32.9) ------------------------------------------------------------------------
template <class R>
struct CanTxMailbox {
  R TIR;   // identifier, request
  R TDTR;  // length, time
  R TDLR;  // data bytes 0..3
  R TDHR;  // data bytes 4..7
};
template <class R>
struct CanRxFifo {
  R RIR;
  R RDTR;
  R RDLR;
  R RDHR;
};
template <class R>
struct CanFilterBank {
  R FR1;
  R FR2;
};
template <class R>
struct CanBlock {
  R MCR;   // 0x000
  R MSR;   // 0x004
  R TSR;   // 0x008
  R RF0R;  // 0x00C
  R RF1R;  // 0x010
  R IER;   // 0x014
  R ESR;   // 0x018
  R BTR;   // 0x01C
  R reserved0[88];
  CanTxMailbox<R> TX[3];  // 0x180
  CanRxFifo<R> RX[2];     // 0x1B0
  R reserved1[12];
  R FMR;   // 0x200
  R FM1R;  // 0x204
  R reserved2;
  R FS1R;  // 0x20C
  R reserved3;
  R FFA1R;  // 0x214
  R reserved4;
  R FA1R;  // 0x21C
  R reserved5[8];
  CanFilterBank<R> FB[28];  // 0x240
};
namespace can {
inline constexpr uint32_t kMcrInrq = 1u << 0, kMcrSleep = 1u << 1, kMcrTxfp = 1u << 2,
                          kMcrRflm = 1u << 3, kMcrNart = 1u << 4, kMcrAwum = 1u << 5,
                          kMcrAbom = 1u << 6, kMcrTtcm = 1u << 7, kMcrReset = 1u << 15,
                          kMcrDbf = 1u << 16;
inline constexpr uint32_t kMsrInak = 1u << 0, kMsrSlak = 1u << 1, kMsrErri = 1u << 2;
inline constexpr uint32_t kTsrRqcp0 = 1u << 0, kTsrTxok0 = 1u << 1, kTsrAlst0 = 1u << 2,
                          kTsrTerr0 = 1u << 3, kTsrAbrq0 = 1u << 7;
constexpr uint32_t tsr_rqcp(uint32_t mb) {
  return kTsrRqcp0 << (8u * mb);
}
constexpr uint32_t tsr_alst(uint32_t mb) {
  return kTsrAlst0 << (8u * mb);
}
constexpr uint32_t tsr_terr(uint32_t mb) {
  return kTsrTerr0 << (8u * mb);
}
constexpr uint32_t tsr_abrq(uint32_t mb) {
  return kTsrAbrq0 << (8u * mb);
}
inline constexpr uint32_t kTsrCodeShift = 24, kTsrCodeMask = 0x3u << 24;
constexpr uint32_t tsr_tme(uint32_t mb) {
  return 1u << (26u + mb);
}
inline constexpr uint32_t kTsrTmeAll = 0x7u << 26;
inline constexpr uint32_t kRfrFmpMask = 0x3u, kRfrFull = 1u << 3, kRfrFovr = 1u << 4,
                          kRfrRfom = 1u << 5;
inline constexpr uint32_t kIerTmeie = 1u << 0, kIerFmpie0 = 1u << 1, kIerFfie0 = 1u << 2,
                          kIerFovie0 = 1u << 3, kIerEwgie = 1u << 8, kIerEpvie = 1u << 9,
                          kIerBofie = 1u << 10, kIerLecie = 1u << 11, kIerErrie = 1u << 15;
inline constexpr uint32_t kEsrEwgf = 1u << 0, kEsrEpvf = 1u << 1, kEsrBoff = 1u << 2,
                          kEsrLecShift = 4, kEsrLecMask = 0x7u << 4, kEsrTecShift = 16,
                          kEsrRecShift = 24;
constexpr uint32_t btr(uint32_t brp, uint32_t ts1, uint32_t ts2, uint32_t sjw) {
  return ((brp - 1u) & 0x3FFu) | (((ts1 - 1u) & 0xFu) << 16) | (((ts2 - 1u) & 0x7u) << 20) |
         (((sjw - 1u) & 0x3u) << 24);
}
inline constexpr uint32_t kBtrLbkm = 1u << 30, kBtrSilm = 1u << 31;
// TIR/RIR
inline constexpr uint32_t kIrTxrq = 1u << 0, kIrRtr = 1u << 1, kIrIde = 1u << 2, kIrStidShift = 21,
                          kIrExidShift = 3;
inline constexpr uint32_t kDtrDlcMask = 0xFu, kDtrFmiShift = 8, kDtrTimeShift = 16;
inline constexpr uint32_t kFmrFinit = 1u << 0, kFmrCan2sbShift = 8, kFmrCan2sbMask = 0x3Fu << 8;
inline constexpr uint32_t kFilterBanks = 28;
}  // namespace can

// ---- IWDG (RM0090 19.4) -------------------------------------------------------------------------
template <class R>
struct IwdgBlock {
  R KR;   // 0x00
  R PR;   // 0x04
  R RLR;  // 0x08
  R SR;   // 0x0C
};
namespace iwdg {
inline constexpr uint32_t kKeyUnlock = 0x5555, kKeyReload = 0xAAAA, kKeyStart = 0xCCCC;
inline constexpr uint32_t kSrPvu = 1u << 0, kSrRvu = 1u << 1;
}  // namespace iwdg

// ---- USART (RM0090 30.6) ------------------------------------------------------------------------
template <class R>
struct UsartBlock {
  R SR;    // 0x00
  R DR;    // 0x04
  R BRR;   // 0x08
  R CR1;   // 0x0C
  R CR2;   // 0x10
  R CR3;   // 0x14
  R GTPR;  // 0x18
};
namespace usart {
inline constexpr uint32_t kSrTxe = 1u << 7, kSrTc = 1u << 6, kSrRxne = 1u << 5;
inline constexpr uint32_t kCr1Re = 1u << 2, kCr1Te = 1u << 3, kCr1Ue = 1u << 13;
}  // namespace usart

// ---- DBGMCU (RM0090 38.16): peripherals frozen while the core is halted by a debugger ----------
template <class R>
struct DbgmcuBlock {
  R IDCODE;   // 0x00
  R CR;       // 0x04
  R APB1_FZ;  // 0x08
  R APB2_FZ;  // 0x0C
};
namespace dbgmcu {
inline constexpr uint32_t kApb1Tim2 = 1u << 0, kApb1Tim3 = 1u << 1, kApb1Tim5 = 1u << 3,
                          kApb1Wwdg = 1u << 11, kApb1Iwdg = 1u << 12, kApb1Can1 = 1u << 25;
inline constexpr uint32_t kApb2Tim1 = 1u << 0;
}  // namespace dbgmcu

// ---- Layout checks against the register maps
// -----------------------------------------------------
static_assert(offsetof(RccBlock<MmioReg>, AHB1ENR) == 0x30);
static_assert(offsetof(RccBlock<MmioReg>, APB1ENR) == 0x40);
static_assert(offsetof(RccBlock<MmioReg>, APB2ENR) == 0x44);
static_assert(offsetof(RccBlock<MmioReg>, CSR) == 0x74);
static_assert(offsetof(RccBlock<MmioReg>, PLLI2SCFGR) == 0x84);
static_assert(offsetof(FlashBlock<MmioReg>, OPTCR) == 0x14);
static_assert(offsetof(GpioBlock<MmioReg>, AFR) == 0x20);
static_assert(offsetof(TimBlock<MmioReg>, CNT) == 0x24);
static_assert(offsetof(TimBlock<MmioReg>, BDTR) == 0x44);
static_assert(offsetof(TimBlock<MmioReg>, DMAR) == 0x4C);
static_assert(offsetof(SpiBlock<MmioReg>, DR) == 0x0C);
static_assert(offsetof(AdcBlock<MmioReg>, JSQR) == 0x38);
static_assert(offsetof(AdcBlock<MmioReg>, DR) == 0x4C);
static_assert(offsetof(CanBlock<MmioReg>, BTR) == 0x1C);
static_assert(offsetof(CanBlock<MmioReg>, TX) == 0x180);
static_assert(offsetof(CanBlock<MmioReg>, RX) == 0x1B0);
static_assert(offsetof(CanBlock<MmioReg>, FMR) == 0x200);
static_assert(offsetof(CanBlock<MmioReg>, FS1R) == 0x20C);
static_assert(offsetof(CanBlock<MmioReg>, FFA1R) == 0x214);
static_assert(offsetof(CanBlock<MmioReg>, FA1R) == 0x21C);
static_assert(offsetof(CanBlock<MmioReg>, FB) == 0x240);
static_assert(sizeof(CanBlock<MmioReg>) == 0x240 + 28 * 8);
static_assert(offsetof(IwdgBlock<MmioReg>, SR) == 0x0C);
static_assert(offsetof(UsartBlock<MmioReg>, CR1) == 0x0C);
static_assert(offsetof(DbgmcuBlock<MmioReg>, APB2_FZ) == 0x0C);
static_assert(offsetof(RccBlock<MmioReg>, CIR) == 0x0C);

// The MCU's blocks at their addresses.
namespace mmio {
inline RccBlock<MmioReg>& rcc() {
  return Placed<RccBlock<MmioReg>, addr::kRcc>::get();
}
inline PwrBlock<MmioReg>& pwr() {
  return Placed<PwrBlock<MmioReg>, addr::kPwr>::get();
}
inline FlashBlock<MmioReg>& flash() {
  return Placed<FlashBlock<MmioReg>, addr::kFlash>::get();
}
template <uintptr_t A>
inline GpioBlock<MmioReg>& gpio() {
  return Placed<GpioBlock<MmioReg>, A>::get();
}
template <uintptr_t A>
inline TimBlock<MmioReg>& tim() {
  return Placed<TimBlock<MmioReg>, A>::get();
}
template <uintptr_t A>
inline SpiBlock<MmioReg>& spi() {
  return Placed<SpiBlock<MmioReg>, A>::get();
}
inline AdcBlock<MmioReg>& adc1() {
  return Placed<AdcBlock<MmioReg>, addr::kAdc1>::get();
}
inline AdcCommonBlock<MmioReg>& adc_common() {
  return Placed<AdcCommonBlock<MmioReg>, addr::kAdcCommon>::get();
}
template <uintptr_t A>
inline CanBlock<MmioReg>& can() {
  return Placed<CanBlock<MmioReg>, A>::get();
}
inline DbgmcuBlock<MmioReg>& dbgmcu() {
  return Placed<DbgmcuBlock<MmioReg>, addr::kDbgmcu>::get();
}
inline IwdgBlock<MmioReg>& iwdg() {
  return Placed<IwdgBlock<MmioReg>, addr::kIwdg>::get();
}
template <uintptr_t A>
inline UsartBlock<MmioReg>& usart() {
  return Placed<UsartBlock<MmioReg>, A>::get();
}
}  // namespace mmio

}  // namespace tjc::hal::stm32f4
