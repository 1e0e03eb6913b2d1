// The control step must not allocate: every global operator new / delete of this executable is
// replaced by a counting one (all forms of C++17 and later), a sanity test shows the counter sees
// a std::vector's allocation, then 10000 steps in every mode and compensation count zero.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>

#include "control/fixed_point.hpp"
#include "control/joint_controller.hpp"

namespace {
std::atomic<long> g_allocations{0};
std::atomic<long> g_deallocations{0};

void* counted_alloc(std::size_t size, std::size_t alignment) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  void* p = nullptr;
  if (alignment <= alignof(std::max_align_t)) {
    p = std::malloc(size);
  } else if (posix_memalign(&p, alignment, size) != 0) {
    p = nullptr;
  }
  return p;
}
void counted_free(void* p) noexcept {
  if (p == nullptr) return;
  g_deallocations.fetch_add(1, std::memory_order_relaxed);
  std::free(p);
}
void* throwing_alloc(std::size_t size, std::size_t alignment) {
  void* p = counted_alloc(size, alignment);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
constexpr std::size_t kDefault = alignof(std::max_align_t);
}  // namespace

// Replaceable allocation functions ([new.delete]): plain, array, nothrow, aligned, and the
// matching deletes including the sized ones.
void* operator new(std::size_t n) {
  return throwing_alloc(n, kDefault);
}
void* operator new[](std::size_t n) {
  return throwing_alloc(n, kDefault);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return counted_alloc(n, kDefault);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return counted_alloc(n, kDefault);
}
void* operator new(std::size_t n, std::align_val_t a) {
  return throwing_alloc(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a) {
  return throwing_alloc(n, static_cast<std::size_t>(a));
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted_alloc(n, static_cast<std::size_t>(a));
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept {
  return counted_alloc(n, static_cast<std::size_t>(a));
}
void operator delete(void* p) noexcept {
  counted_free(p);
}
void operator delete[](void* p) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept {
  counted_free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept {
  counted_free(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  counted_free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept {
  counted_free(p);
}

namespace tjc::control {
namespace {

// Volatile sinks keep the optimiser from eliding the sanity allocations (new/delete pairs whose
// pointer does not escape may be removed).
volatile int g_sink = 0;
void* volatile g_escape = nullptr;

TEST(Allocation, CounterSeesAVectorAllocation) {
  const long before = g_allocations.load();
  const long freed_before = g_deallocations.load();
  {
    std::vector<int> v;
    v.push_back(42);
    g_escape = v.data();
    g_sink = v[0];
  }
  EXPECT_GE(g_allocations.load() - before, 1);
  EXPECT_GE(g_deallocations.load() - freed_before, 1);
  // The aligned and array forms are counted too.
  struct alignas(64) Wide {
    char c[64];
  };
  const long mid = g_allocations.load();
  Wide* w = new Wide[2];
  g_escape = w;
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(w) % 64, 0u);  // the aligned form was used
  delete[] w;
  EXPECT_EQ(g_allocations.load() - mid, 1);
}

template <typename S>
long allocations_over_steps() {
  using Ops = ScalarOps<S>;
  long total = 0;
  for (Compensation comp : {Compensation::none, Compensation::dob, Compensation::friction}) {
    for (LoopMode mode : {LoopMode::torque, LoopMode::position}) {
      ControllerConfig cfg;
      cfg.compensation = comp;
      cfg.pd.gravity_torque_nm = 11.47;
      JointController<S> c;
      const long before = g_allocations.load();
      // configure and reset belong to the allocation-free path as well.
      EXPECT_FALSE(c.configure(cfg));
      c.reset(Ops::from_double(0.01));
      ControlInput<S> in;
      for (int k = 0; k < 10000; ++k) {
        const double t = k * 1e-3;
        in.torque_ref_nm = Ops::from_double(std::sin(t));
        in.angle_ref_rad = Ops::from_double(0.5 * std::sin(3.14159 * t));
        in.joint_torque_nm = Ops::from_double(0.9 * std::sin(t));
        in.link_angle_rad = Ops::from_double(0.45 * std::sin(3.14159 * t));
        in.motor_counts_delta = static_cast<int32_t>(k % 17) - 8;
        in.link_counts_delta = static_cast<int32_t>(k % 5) - 2;
        const ControlOutput<S> out = c.step(mode, in);
        in.applied_motor_torque_nm = out.motor_torque_nm;
        g_sink = g_sink + (out.output_saturated ? 1 : 0);
      }
      total += g_allocations.load() - before;
    }
  }
  return total;
}

TEST(Allocation, TenThousandFloatStepsInEveryModeAllocateNothing) {
  EXPECT_EQ(allocations_over_steps<float>(), 0);
}

TEST(Allocation, TenThousandQ16StepsInEveryModeAllocateNothing) {
  EXPECT_EQ(allocations_over_steps<Q16>(), 0);
}

}  // namespace
}  // namespace tjc::control
