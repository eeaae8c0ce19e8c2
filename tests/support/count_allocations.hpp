#pragma once
// Counts the heap allocations of the test program that includes this, so a test can check that
// a hot path allocates nothing. Include it in one source file of a program only.
//
// What is counted: every malloc, calloc, realloc, aligned_alloc, posix_memalign and memalign of
// the program (this file defines them and forwards to glibc's __libc_* entry points), and so
// every `operator new` (libstdc++'s calls malloc), Eigen's aligned buffers, Box2D's pools and
// what any library the program links allocates through them.
//
// Under AddressSanitizer the sanitizer owns malloc, so only `operator new` is replaced and
// counted there (the nothrow forms too: ASan's own would otherwise hand out blocks that reach
// our free()). `roel::testing::counts_malloc` says which of the two the program has.
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define ROEL_COUNT_OPERATOR_NEW_ONLY 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ROEL_COUNT_OPERATOR_NEW_ONLY 1
#endif
#endif

namespace roel::testing {
inline std::atomic<long> allocations{0};
#ifdef ROEL_COUNT_OPERATOR_NEW_ONLY
inline constexpr bool counts_malloc = false;
#else
inline constexpr bool counts_malloc = true;
#endif
}  // namespace roel::testing

#ifdef ROEL_COUNT_OPERATOR_NEW_ONLY
// Not inlined: GCC would otherwise pair the free() with new-expressions and warn
// (-Wmismatched-new-delete); this pair is the standard way to replace them.
[[gnu::noinline]] void* operator new(std::size_t size) {
  ++roel::testing::allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  ++roel::testing::allocations;
  return std::malloc(size == 0 ? 1 : size);
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
#else
// glibc's own allocator under its internal names: what malloc & co. forward to here.
extern "C" {
void* __libc_malloc(std::size_t) noexcept;
void* __libc_calloc(std::size_t, std::size_t) noexcept;
void* __libc_realloc(void*, std::size_t) noexcept;
void* __libc_memalign(std::size_t, std::size_t) noexcept;
void __libc_free(void*) noexcept;

// Defined in the executable, these take precedence over libc's for every shared library too.
void* malloc(std::size_t size) noexcept {
  ++roel::testing::allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) noexcept {
  ++roel::testing::allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* p, std::size_t size) noexcept {
  ++roel::testing::allocations;
  return __libc_realloc(p, size);
}
void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  ++roel::testing::allocations;
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) noexcept {
  ++roel::testing::allocations;
  return __libc_memalign(alignment, size);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  ++roel::testing::allocations;
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return 22;  // EINVAL
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr && size != 0) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void free(void* p) noexcept { __libc_free(p); }
}
#endif
