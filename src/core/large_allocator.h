// An allocator for the few large, short-lived buffers of a run (the trace, the CSV buffer):
// blocks of at least kLargeBlockBytes are carved from mappings of whole 2 MiB pages advised as
// transparent huge pages (LargeRegions below), so they fault in once instead of once per
// 4 KiB page. On this project's VMs a page fault costs about 13 us: an 800 KB trace took 2.6 ms
// to touch, 0.07 ms as one huge page (docs/benchmarks.md). Smaller blocks go to operator new. Where
// the kernel has no huge pages (THP "never") the advice is ignored and the pages fault in as
// before.
#pragma once

#include <sys/mman.h>

#include <atomic>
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

// One freed region kept per thread for the next region of as many huge pages, so that a thread
// running one scenario after another (a Monte Carlo check: a 320 KB trace per plant) maps,
// faults in and has the kernel zero its huge page once, not once per run (kernel page clearing
// and unmapping were ~2 % of the check benchmark's profile). Only the memory is reused: every
// element is still written by the container before it is read.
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

// Large blocks are carved from regions: mappings of whole huge pages, 2 MiB-aligned, each with
// a header that counts the blocks in it. A thread carves its blocks one after another from its
// current one-page region while they fit, so that a run's trace and CSV buffer (0.9 MB and
// 256 KiB for the 10 s benchmark) share one huge page instead of having the kernel clear two:
// on this project's VMs clearing fresh memory is what varies most in a run's time
// (docs/benchmarks.md). A block that does not fit gets a region of its own. Every block of a
// region lies in its first huge page, so a block's region is its address rounded down to 2 MiB.
// Blocks may be freed on any thread; the region goes when its count reaches zero.
struct alignas(64) LargeRegionHeader {
  std::atomic<long> refs;  // the blocks carved from it, plus one while it is a thread's current
  std::size_t size;        // [bytes] of the mapping
};
inline constexpr std::size_t kLargeRegionHeaderBytes = sizeof(LargeRegionHeader);
inline constexpr std::size_t kLargeBlockAlign = 64;

inline LargeRegionHeader* LargeRegionOf(const void* block) {
  return reinterpret_cast<LargeRegionHeader*>(reinterpret_cast<std::uintptr_t>(block) &
                                              ~(kHugePageBytes - 1));
}

// Drops one reference; the last one returns the region to this thread's cache or unmaps it
// (`cache` false: straight to munmap, for a thread's own exit).
inline void ReleaseLargeRegion(LargeRegionHeader* r, bool cache = true) noexcept {
  if (r->refs.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
  const std::size_t size = r->size;
  if (!cache || !LargeBlockCache::ThisThread().Keep(r, size)) ::munmap(r, size);
}

class LargeRegions {
 public:
  ~LargeRegions() {
    if (current_) ReleaseLargeRegion(current_, /*cache=*/false);
  }
  // A block of `bytes`, kLargeBlockAlign-aligned, or nullptr if no memory could be mapped.
  void* Allocate(std::size_t bytes) {
    const std::size_t n = (bytes + kLargeBlockAlign - 1) & ~(kLargeBlockAlign - 1);
    if (current_) {
      // Only this thread adds blocks to its current region: a count of one means every block
      // has been freed, and the region is carved again from the start.
      if (current_->refs.load(std::memory_order_acquire) == 1) used_ = kLargeRegionHeaderBytes;
      if (n <= kHugePageBytes - used_) {
        void* p = reinterpret_cast<char*>(current_) + used_;
        used_ += n;
        current_->refs.fetch_add(1, std::memory_order_relaxed);
        return p;
      }
    }
    const std::size_t size = LargeBlockSize(kLargeRegionHeaderBytes + n);
    void* m = LargeBlockCache::ThisThread().Take(size);
    if (!m) m = MapLargeBlock(size);
    if (!m) return nullptr;
    auto* r = ::new (m) LargeRegionHeader;
    r->size = size;
    // A one-page region with room left becomes the current one.
    const bool current = size == kHugePageBytes;
    r->refs.store(current ? 2 : 1, std::memory_order_relaxed);
    if (current) {
      if (current_) ReleaseLargeRegion(current_);
      current_ = r;
      used_ = kLargeRegionHeaderBytes + n;
    }
    return reinterpret_cast<char*>(r) + kLargeRegionHeaderBytes;
  }
  static void Free(void* block) noexcept { ReleaseLargeRegion(LargeRegionOf(block)); }
  static LargeRegions& ThisThread() {
    thread_local LargeRegions regions;
    return regions;
  }

 private:
  LargeRegionHeader* current_ = nullptr;
  std::size_t used_ = 0;
};

template <class T>
struct LargeAllocator {
  static_assert(alignof(T) <= kLargeBlockAlign);
  using value_type = T;
  LargeAllocator() = default;
  template <class U>
  LargeAllocator(const LargeAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    if (n > (SIZE_MAX - 4 * kHugePageBytes) / sizeof(T)) throw std::bad_alloc();
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kLargeBlockBytes) return static_cast<T*>(::operator new(bytes));
    if (void* p = LargeRegions::ThisThread().Allocate(bytes)) return static_cast<T*>(p);
    throw std::bad_alloc();
  }
  // The size tells which of the two a block came from.
  void deallocate(T* p, std::size_t n) noexcept {
    const std::size_t bytes = n * sizeof(T);
    if (bytes < kLargeBlockBytes) ::operator delete(p);
    else LargeRegions::Free(p);
  }
  template <class U>
  bool operator==(const LargeAllocator<U>&) const noexcept { return true; }
};

}  // namespace hydtune
