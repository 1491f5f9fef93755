// An allocator for the few large, short-lived buffers of a run (the trace, the CSV buffer):
// blocks of at least kLargeBlockBytes are mapped 2 MiB-aligned and advised as transparent huge
// pages, so they fault in once instead of once per 4 KiB page. On this project's VMs a page
// fault costs about 13 us: an 800 KB trace took 2.6 ms to touch, 0.07 ms as one huge page
// (README "Speed"). Smaller blocks go to operator new. Where the kernel has no huge pages (THP
// "never") the advice is ignored and the pages fault in as before.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>

namespace hydtune {

// Under AddressSanitizer every block goes to operator new, so that the sanitizer still guards
// the trace and the CSV buffer.
#if defined(__SANITIZE_ADDRESS__)
#define HYDTUNE_LARGE_BLOCKS_MAPPED 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HYDTUNE_LARGE_BLOCKS_MAPPED 0
#endif
#endif
#ifndef HYDTUNE_LARGE_BLOCKS_MAPPED
#define HYDTUNE_LARGE_BLOCKS_MAPPED 1
#endif

inline constexpr std::size_t kLargeBlockBytes =
    HYDTUNE_LARGE_BLOCKS_MAPPED ? 256 * 1024 : SIZE_MAX;
inline constexpr std::size_t kHugePageBytes = 2 * 1024 * 1024;

// The bytes of the whole huge pages a block of `bytes` takes.
inline std::size_t LargeBlockSize(std::size_t bytes) {
  return (bytes + kHugePageBytes - 1) / kHugePageBytes * kHugePageBytes;
}

// Returns a kHugePageBytes-aligned block of whole huge pages, or nullptr.
inline void* MapLargeBlock(std::size_t bytes) {
  const std::size_t size = LargeBlockSize(bytes);
  void* raw = ::mmap(nullptr, size + kHugePageBytes, PROT_READ | PROT_WRITE,
                     MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (raw == MAP_FAILED) return nullptr;
  // Trim to an aligned block: the slack before and after goes back.
  const auto base = reinterpret_cast<std::uintptr_t>(raw);
  const std::uintptr_t aligned = (base + kHugePageBytes - 1) & ~(kHugePageBytes - 1);
  if (aligned > base) ::munmap(raw, aligned - base);
  const std::uintptr_t end = base + size + kHugePageBytes;
  if (end > aligned + size) ::munmap(reinterpret_cast<void*>(aligned + size), end - aligned - size);
  void* p = reinterpret_cast<void*>(aligned);
#ifdef MADV_HUGEPAGE
  ::madvise(p, size, MADV_HUGEPAGE);  // advice only: ignored without THP
#endif
  return p;
}

inline void UnmapLargeBlock(void* p, std::size_t bytes) { ::munmap(p, LargeBlockSize(bytes)); }

// One freed block kept per thread for the next large allocation of as many huge pages, so that
// a thread running one scenario after another (a Monte Carlo check: a 320 KB trace per plant)
// maps, faults in and has the kernel zero its huge page once, not once per run (kernel page
// clearing and unmapping were ~2 % of the check benchmark's profile). Only the memory is reused:
// every element is still written by the container before it is read.
class LargeBlockCache {
 public:
  ~LargeBlockCache() {
    if (block_) ::munmap(block_, size_);
  }
  // A block of `size` (a multiple of kHugePageBytes) bytes, or nullptr.
  void* Take(std::size_t size) {
    if (!block_ || size != size_) return nullptr;
    void* p = block_;
    block_ = nullptr;
    return p;
  }
  // Blocks above this are unmapped at once, not held until the thread ends.
  static constexpr std::size_t kMaxBytes = 32 * kHugePageBytes;
  // True if the block (`size` bytes) was kept; false if the cache holds one already or the
  // block is larger than kMaxBytes.
  bool Keep(void* p, std::size_t size) {
    if (block_ || size > kMaxBytes) return false;
    block_ = p;
    size_ = size;
    return true;
  }
  static LargeBlockCache& ThisThread() {
    thread_local LargeBlockCache cache;
    return cache;
  }

 private:
  void* block_ = nullptr;
  std::size_t size_ = 0;
};

template <class T>
struct LargeAllocator {
  using value_type = T;
  LargeAllocator() = default;
  template <class U>
  LargeAllocator(const LargeAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > (SIZE_MAX - 2 * kHugePageBytes) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kLargeBlockBytes) return static_cast<T*>(::operator new(bytes));
    if (void* p = LargeBlockCache::ThisThread().Take(LargeBlockSize(bytes)))
      return static_cast<T*>(p);
    if (void* p = MapLargeBlock(bytes)) return static_cast<T*>(p);
    throw std::bad_alloc();
  }
  // The size tells which of the two a block came from; a mapped one goes back to this thread's
  // cache (which hands out a block only for the same number of huge pages) or is unmapped.
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kLargeBlockBytes) ::operator delete(p);
    else if (!LargeBlockCache::ThisThread().Keep(p, LargeBlockSize(bytes)))
      UnmapLargeBlock(p, bytes);
  }
  template <class U>
  bool operator==(const LargeAllocator<U>&) const noexcept { return true; }
};

}  // namespace hydtune
