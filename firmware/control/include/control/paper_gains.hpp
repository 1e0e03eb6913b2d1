// The one conversion of the paper's Table 2 gains to SI (see docs/CONTROL.md).
// Table 2's PI output is a motor current in mA per Nm of joint-torque error, and KI a per-sample
// sum (I += KI * e, no dt). With the motor torque constant kt [Nm/A] and the period T [s]:
//   Kp [Nm_motor / Nm_joint] = KP * 1e-3 * kt,      Ki [1/s] = KI * 1e-3 * kt / T.
// KPP [Nm/rad] and KPD [Nm s/rad] are joint-torque gains already.
#pragma once

namespace tjc::control {

struct PaperGains {
  double kpp;  // position P, Nm/rad
  double kpd;  // position D, Nm s/rad
  double kp;   // torque P, mA/Nm
  double ki;   // torque I, mA/(Nm sample)
};

inline constexpr PaperGains kPaperDobGains{8.0, 0.4, 420.0, 40.0};
inline constexpr PaperGains kPaperFrictionGains{7.0, 0.4, 320.0, 35.0};
// RE30 24 V winding, the motor Table 1's inertia matches.
inline constexpr double kPaperTorqueConstantNmPerA = 25.9e-3;

struct SiTorqueGains {
  double kp;  // Nm motor per Nm joint
  double ki;  // 1/s
};

constexpr SiTorqueGains to_si(const PaperGains& g, double torque_constant_nm_per_a,
                              double period_s) noexcept {
  return {g.kp * 1e-3 * torque_constant_nm_per_a,
          g.ki * 1e-3 * torque_constant_nm_per_a / period_s};
}

}  // namespace tjc::control
