// arena.h - a bounded arena for the C++ allocations of the face test.
//
// OpenCV's detectMultiScale, resize and setTo allocate on every call (11
// operator new calls per frameset on the shipped configuration, 3-124 per
// cascade run in docs/facts.md), all through the global operator new
// (traced with the LD_PRELOAD counter); a few of those blocks live on
// from one call to the next (OpenCV keeps a UMat header). While an
// ArenaScope is alive on a thread, this file's replacement of the global
// operator new serves that thread's allocations from its Arena: one block
// allocated at FaceDetector::Load, cut into power-of-two size classes
// (32 B to 1 MiB) with a free list each, so a freed block is reused by the
// next request of its class and the arena's use settles at the high-water
// mark of one face test. The heap sees nothing. A request that does not fit
// (no room left, larger than the largest class, alignment above 16) is
// counted (overflows) and goes to the heap, where the malloc counter of
// tests/daemon/test_no_alloc.c would see it.
//
// The replacement operators behave as the standard ones everywhere else
// (malloc, new_handler, std::bad_alloc; nothrow and aligned forms): outside
// a scope, and on every other thread, nothing changes. operator delete
// finds the arena a pointer came from by address, whichever thread deletes
// it (a spinlock guards the free lists). Not built under ASan (the
// sanitizer's own operator new stays). Internal C++ header.
#ifndef MOCAP_FUSION_ARENA_H
#define MOCAP_FUSION_ARENA_H

#include <atomic>
#include <cstddef>

namespace mocap {

class Arena {
 public:
  static constexpr size_t kDefaultBytes = 512 << 10;
  static constexpr int kClasses = 16;  // 32 B << 0..15: up to 1 MiB

  struct Stats {
    size_t bytes;     // capacity
    size_t high;      // bytes cut from the block so far (its high water)
    long allocs;      // blocks served
    long overflows;   // requests that went to the heap
    long live;        // blocks in use now
  };

  Arena() = default;
  Arena(const Arena &) = delete;
  Arena &operator=(const Arena &) = delete;
  // Gives the block back, unless blocks of it are still in use: then it
  // stays (registered) so that their delete finds it.
  ~Arena();

  // Allocate the block (bytes) and register it. false when out of memory
  // or when every registry slot is taken (then no arena: the heap serves).
  bool Init(size_t bytes = kDefaultBytes);
  bool Ready() const { return base_ != nullptr; }
  Stats GetStats() const;

  // For the replacement operators (arena.cpp).
  void *Alloc(size_t n, size_t align);
  void Free(void *p);
  bool Contains(const void *p) const {
    const char *c = static_cast<const char *>(p);
    return c >= base_ && c < base_ + cap_;
  }

 private:
  void Lock();
  void Unlock() { lock_.clear(std::memory_order_release); }

  char *base_ = nullptr;
  size_t cap_ = 0;
  size_t cut_ = 0;                     // bytes cut into blocks so far
  void *free_[kClasses] = {};          // free list per size class
  std::atomic_flag lock_ = ATOMIC_FLAG_INIT;
  std::atomic<long> live_{0};
  long allocs_ = 0, overflows_ = 0;
  int slot_ = -1;
};

// While alive, operator new on this thread is served from the arena (a may
// be null or not initialised: then nothing changes). Scopes do not nest.
class ArenaScope {
 public:
  explicit ArenaScope(Arena *a);
  ~ArenaScope();
  ArenaScope(const ArenaScope &) = delete;
  ArenaScope &operator=(const ArenaScope &) = delete;

 private:
  Arena *a_;
};

}  // namespace mocap

#endif  // MOCAP_FUSION_ARENA_H
