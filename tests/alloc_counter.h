// alloc_counter.h - the heap allocation counter of the in-process
// zero-allocation tests (test code, C++, included once per program): this
// program's malloc, calloc, realloc and posix_memalign count while
// g_armed is set (shared libraries and operator new come through them too),
// then hand over to glibc's. Under ASan the allocator is ASan's:
// interposing glibc's would hand it pointers it never made, so nothing is
// interposed there and those tests skip (and say so).
#ifndef MOCAP_TESTS_ALLOC_COUNTER_H
#define MOCAP_TESTS_ALLOC_COUNTER_H

#include <atomic>
#include <cstddef>

extern "C" void *__libc_malloc(size_t);
extern "C" void *__libc_calloc(size_t, size_t);
extern "C" void *__libc_realloc(void *, size_t);
extern "C" void *__libc_memalign(size_t, size_t);

static std::atomic<long> g_allocs{0};
static std::atomic<int> g_armed{0};

#if !defined(__SANITIZE_ADDRESS__)
extern "C" void *malloc(size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs++;
  return __libc_malloc(n);
}
extern "C" void *calloc(size_t a, size_t b) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs++;
  return __libc_calloc(a, b);
}
extern "C" void *realloc(void *p, size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs++;
  return __libc_realloc(p, n);
}
extern "C" int posix_memalign(void **p, size_t a, size_t n) {
  if (g_armed.load(std::memory_order_relaxed)) g_allocs++;
  *p = __libc_memalign(a, n);
  return *p ? 0 : 12;
}
#endif

#endif  // MOCAP_TESTS_ALLOC_COUNTER_H
