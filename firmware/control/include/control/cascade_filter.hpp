// Run-time half of cascade_design.hpp: N first-order sections sharing one pole, and an output
// combination of their states. O(N) per step, no allocation, no branches on data.
#pragma once

#include <array>
#include <cmath>
#include <type_traits>
#include <utility>

#include "control/cascade_design.hpp"
#include "control/scalar.hpp"

namespace tjc::control {

template <typename S>
class CascadeFilter {
 public:
  using Ops = ScalarOps<S>;

  // Configuration time. `max_abs_input` is the largest input magnitude expected; in fixed point the
  // input is scaled by a power of two so the states use the whole range (more resolution for the
  // small signals the DOB sees), and the output coefficients undo the scale.
  void configure(const CascadeDesign& design, double max_abs_input) noexcept {
    order_ = static_cast<std::size_t>(design.order);
    section_gain_ = Ops::coef(design.section_gain);
    section_keep_ = Ops::coef(1.0 - design.section_gain);
    input_shift_ = 0;
    if constexpr (!Ops::kIsFloatingPoint) {
      while (input_shift_ < 20 &&
             max_abs_input * std::ldexp(1.0, input_shift_ + 1) <= Ops::kHeadroom) {
        ++input_shift_;
      }
    }
    std::array<double, kMaxCascadeOrder> scaled{};
    double dc_gain = 0.0;
    for (std::size_t i = 0; i < order_; ++i) {
      scaled[i] = design.output[i] / std::ldexp(1.0, input_shift_);
      dc_gain += design.output[i];
    }
    output_ = Ops::template CoefVector<kMaxCascadeOrder>::from_doubles(scaled);
    dc_gain_ = Ops::coef(dc_gain);
    reset(S{});
  }

  // Puts every section at the steady state of a constant input (bumpless start). The control
  // tick calls it when the drive comes on: one store per state, straight-line code whatever the
  // unit is optimised for (the states beyond the order are set too, and never read), and no
  // output sum.
  void reset(S steady_input) noexcept {
    const S scaled = Ops::scale_pow2(steady_input, input_shift_);
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      ((state_[I] = scaled), ...);
    }
    (std::make_index_sequence<kMaxCascadeOrder>{});
  }
  // output() after reset(steady_input), without the sum: the input times the DC gain (the sum of
  // the output weights, 1 up to the design's rounding for a unit-gain filter).
  S steady_output(S steady_input) const noexcept { return steady_input * dc_gain_; }

  // One period: `input` is the value held over the period that just ended.
  S step(S input) noexcept {
    // The order as a constant in each case: straight-line code, no loop counter or index.
    switch (order_) {
      case 1:
        return step_n<1>(input);
      case 2:
        return step_n<2>(input);
      case 3:
        return step_n<3>(input);
      case 4:
        return step_n<4>(input);
      case 5:
        return step_n<5>(input);
      case 6:
        return step_n<6>(input);
      default:
        return S{};  // not configured
    }
  }

  S output() const noexcept { return output_.dot(state_, order_); }
  std::size_t order() const noexcept { return order_; }

  // step() for a filter of order N (== order(), the caller's dispatch: filters of one order, e.g.
  // the DOB's two branches, share one switch).
  template <std::size_t N>
  S step_n(S input) noexcept {
    static_assert(N >= 1 && N <= kMaxCascadeOrder && kMaxCascadeOrder == 6, "one case per order");
    // Floating point never scales its input (configure leaves the shift at 0).
    S upstream_previous = Ops::kIsFloatingPoint ? input : Ops::scale_pow2(input, input_shift_);
    for (std::size_t i = 0; i < N; ++i) {
      const S old = state_[i];
      if constexpr (Ops::kIsFloatingPoint) {
        // old (1 - g) + u g: a multiply and a multiply-add, and old stays in its register for the
        // next section (old + (u - old) g accumulates into a copy of it).
        state_[i] = old * section_keep_ + upstream_previous * section_gain_;
      } else {
        state_[i] = old + (upstream_previous - old) * section_gain_;
      }
      upstream_previous = old;
    }
    return output_.dot(state_, N);
  }

 private:
  std::array<S, kMaxCascadeOrder> state_{};
  typename Ops::template CoefVector<kMaxCascadeOrder> output_{};
  CoefOf<S> dc_gain_{};
  CoefOf<S> section_gain_{};
  CoefOf<S> section_keep_{};  // 1 - section_gain_ (floating point)
  std::size_t order_ = 0;
  int input_shift_ = 0;
};

}  // namespace tjc::control
