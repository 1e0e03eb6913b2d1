// Target-SIL images only. Eigen's level-3 kernels (the LU solve inside the matrix exponential
// the plant's constructor computes with fixed-size 5x5 and 8x8 matrices) keep a malloc fallback
// for workspaces above EIGEN_STACK_ALLOCATION_LIMIT; with these sizes the workspace is always on
// the stack, but the call site is still linked. Instead of newlib's allocator (there is no heap:
// the linker script has none and _sbrk does not exist) these stubs end the run with exit code 3:
// a heap use anywhere in the target-SIL fails its test. The real image has no such stubs and
// links no allocator at all (image_report.py checks both).
#include <cstddef>

#include "semihosting.hpp"

extern "C" {
[[noreturn]] __attribute__((used)) void tjc_heap_trap() {
  tjc::target::semihosting::write0("PROBLEM: heap allocation in a no-heap image\n");
  tjc::target::semihosting::exit(3);
}
void* malloc(std::size_t) {
  tjc_heap_trap();
}
void free(void* p) {
  if (p != nullptr) tjc_heap_trap();
}
void* calloc(std::size_t, std::size_t) {
  tjc_heap_trap();
}
void* realloc(void*, std::size_t) {
  tjc_heap_trap();
}
}
