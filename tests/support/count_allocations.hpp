#pragma once
// Counts every `operator new` of the test program that includes this, so a test can check that
// a hot path allocates nothing. It replaces the global operator new/delete: include it in one
// source file of a program only. malloc itself (Box2D's pools, Eigen's aligned buffers) is not
// counted.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace roel::testing {
inline std::atomic<long> allocations{0};
}  // namespace roel::testing

// Not inlined: GCC would otherwise pair the free() with new-expressions and warn
// (-Wmismatched-new-delete); this pair is the standard way to replace them.
[[gnu::noinline]] void* operator new(std::size_t size) {
  ++roel::testing::allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
// The nothrow forms too (std::stable_sort's buffer uses them): a sanitizer runtime supplies its
// own otherwise, whose blocks would then reach the free() below.
[[gnu::noinline]] void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++roel::testing::allocations;
  return std::malloc(size == 0 ? 1 : size);
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
