// arena.cpp - see arena.h. The global operator new and delete of the
// program are replaced here (the C++ standard allows a program one
// definition of each; this object is linked whenever fusion is, since
// front.cpp uses the Arena).
#include "arena.h"

#include <cstdint>
#include <cstdlib>
#include <new>

namespace mocap {

namespace {

// Registered arenas, for operator delete to find a pointer's owner.
constexpr int kMaxArenas = 16;
std::atomic<Arena *> g_arenas[kMaxArenas];
thread_local Arena *t_arena = nullptr;

// (only operator delete uses it, and ASan builds keep their own)
[[maybe_unused]] Arena *Owner(const void *p) {
  for (int i = 0; i < kMaxArenas; i++) {
    Arena *a = g_arenas[i].load(std::memory_order_acquire);
    if (a && a->Contains(p)) return a;
  }
  return nullptr;
}

}  // namespace

bool Arena::Init(size_t bytes) {
  if (base_) return true;
  void *p = std::malloc(bytes);
  if (!p) return false;
  for (int i = 0; i < kMaxArenas; i++) {
    Arena *none = nullptr;
    if (g_arenas[i].compare_exchange_strong(none, this)) {
      base_ = static_cast<char *>(p);
      cap_ = bytes;
      slot_ = i;
      return true;
    }
  }
  std::free(p);
  return false;
}

Arena::~Arena() {
  if (!base_) return;
  if (live_.load() != 0) return;  // parked: see arena.h
  g_arenas[slot_].store(nullptr, std::memory_order_release);
  std::free(base_);
}

Arena::Stats Arena::GetStats() const {
  return Stats{cap_, cut_, allocs_, overflows_, live_.load()};
}

void Arena::Lock() {
  while (lock_.test_and_set(std::memory_order_acquire)) {
  }
}

// A block: a 16-byte header holding its size class, then the caller's
// bytes (16-aligned, as operator new's are); a free block's first word
// links the free list.
namespace {
constexpr size_t kHeader = 16;
constexpr size_t kMinBlock = 32;
}  // namespace

void *Arena::Alloc(size_t n, size_t align) {
  int k = 0;
  while (k < kClasses && (kMinBlock << k) < n + kHeader) k++;
  Lock();
  if (!base_ || align > kHeader || k == kClasses) {
    overflows_++;
    Unlock();
    return nullptr;
  }
  char *b = static_cast<char *>(free_[k]);
  if (b) {
    free_[k] = *reinterpret_cast<void **>(b + kHeader);
  } else if (cap_ - cut_ >= (kMinBlock << k)) {
    b = base_ + cut_;
    cut_ += kMinBlock << k;
    *reinterpret_cast<uint32_t *>(b) = static_cast<uint32_t>(k);
  } else {
    overflows_++;
    Unlock();
    return nullptr;
  }
  allocs_++;
  Unlock();
  live_.fetch_add(1, std::memory_order_relaxed);
  return b + kHeader;
}

void Arena::Free(void *p) {
  char *b = static_cast<char *>(p) - kHeader;
  const uint32_t k = *reinterpret_cast<uint32_t *>(b);
  Lock();
  *reinterpret_cast<void **>(p) = free_[k];
  free_[k] = b;
  Unlock();
  live_.fetch_sub(1, std::memory_order_relaxed);
}

ArenaScope::ArenaScope(Arena *a) : a_(a && a->Ready() ? a : nullptr) {
  if (a_) t_arena = a_;
}

ArenaScope::~ArenaScope() {
  if (a_) t_arena = nullptr;
}

}  // namespace mocap

#if !defined(__SANITIZE_ADDRESS__)

namespace {

void *FromArena(size_t n, size_t align) {
  mocap::Arena *a = mocap::t_arena;
  return a ? a->Alloc(n, align) : nullptr;
}

// The standard's throwing allocation: the heap, new_handler, bad_alloc.
void *HeapOrThrow(size_t n, size_t align) {
  for (;;) {
    void *p;
    if (align <= alignof(std::max_align_t))
      p = std::malloc(n ? n : 1);
    else
      p = std::aligned_alloc(align, (n + align - 1) / align * align);
    if (p) return p;
    std::new_handler h = std::get_new_handler();
    if (!h) throw std::bad_alloc();
    h();
  }
}

void *New(size_t n, size_t align) {
  void *p = FromArena(n, align);
  return p ? p : HeapOrThrow(n, align);
}

void *NewNothrow(size_t n, size_t align) noexcept {
  void *p = FromArena(n, align);
  if (p) return p;
  try {
    return HeapOrThrow(n, align);
  } catch (...) {
    return nullptr;
  }
}

void Delete(void *p) noexcept {
  if (!p) return;
  mocap::Arena *a = mocap::Owner(p);
  if (a)
    a->Free(p);
  else
    std::free(p);
}

constexpr size_t kAlign = alignof(std::max_align_t);

}  // namespace

void *operator new(size_t n) { return New(n, kAlign); }
void *operator new[](size_t n) { return New(n, kAlign); }
void *operator new(size_t n, const std::nothrow_t &) noexcept {
  return NewNothrow(n, kAlign);
}
void *operator new[](size_t n, const std::nothrow_t &) noexcept {
  return NewNothrow(n, kAlign);
}
void *operator new(size_t n, std::align_val_t al) {
  return New(n, static_cast<size_t>(al));
}
void *operator new[](size_t n, std::align_val_t al) {
  return New(n, static_cast<size_t>(al));
}
void *operator new(size_t n, std::align_val_t al, const std::nothrow_t &) noexcept {
  return NewNothrow(n, static_cast<size_t>(al));
}
void *operator new[](size_t n, std::align_val_t al, const std::nothrow_t &) noexcept {
  return NewNothrow(n, static_cast<size_t>(al));
}
void operator delete(void *p) noexcept { Delete(p); }
void operator delete[](void *p) noexcept { Delete(p); }
void operator delete(void *p, size_t) noexcept { Delete(p); }
void operator delete[](void *p, size_t) noexcept { Delete(p); }
void operator delete(void *p, const std::nothrow_t &) noexcept { Delete(p); }
void operator delete[](void *p, const std::nothrow_t &) noexcept { Delete(p); }
void operator delete(void *p, std::align_val_t) noexcept { Delete(p); }
void operator delete[](void *p, std::align_val_t) noexcept { Delete(p); }
void operator delete(void *p, size_t, std::align_val_t) noexcept { Delete(p); }
void operator delete[](void *p, size_t, std::align_val_t) noexcept { Delete(p); }
void operator delete(void *p, std::align_val_t, const std::nothrow_t &) noexcept {
  Delete(p);
}
void operator delete[](void *p, std::align_val_t, const std::nothrow_t &) noexcept {
  Delete(p);
}

#endif  // !__SANITIZE_ADDRESS__
