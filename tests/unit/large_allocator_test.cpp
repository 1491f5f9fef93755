// LargeAllocator: large blocks carved from huge-page-advised regions, operator new below the
// threshold.
#include "core/large_allocator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <new>
#include <numeric>
#include <thread>
#include <vector>

namespace hydtune {
namespace {

TEST(LargeAllocator, ALargeBlockLiesInTheFirstHugePageOfItsRegionAndHoldsItsData) {
  LargeAllocator<double> a;
  const std::size_t n = 3 * kHugePageBytes / sizeof(double) + 17;  // spans four huge pages
  double* p = a.allocate(n);
  if (HYDTUNE_LARGE_BLOCKS_MAPPED) {
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % kLargeBlockAlign, 0u);
    const auto* r = LargeRegionOf(p);
    EXPECT_EQ(reinterpret_cast<const char*>(p) - reinterpret_cast<const char*>(r),
              static_cast<std::ptrdiff_t>(kLargeRegionHeaderBytes));
    EXPECT_EQ(r->size, 4 * kHugePageBytes);  // the header does not fit beside it in three
    EXPECT_EQ(r->refs.load(), 1);
  }
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<double>(i);
  EXPECT_EQ(p[n - 1], static_cast<double>(n - 1));
  a.deallocate(p, n);
}

TEST(LargeAllocator, SmallBlocksComeFromOperatorNew) {
  LargeAllocator<char> a;
  char* p = a.allocate(100);
  p[99] = 'x';
  EXPECT_EQ(p[99], 'x');
  a.deallocate(p, 100);
}

TEST(LargeAllocator, AVectorGrowingThroughTheThresholdKeepsItsContents) {
  std::vector<double, LargeAllocator<double>> v;
  const std::size_t n = 1024 * 1024 / sizeof(double);  // past the 256 KiB threshold (not ASan's)
  for (std::size_t i = 0; i < n; ++i) v.push_back(static_cast<double>(i));
  std::vector<double> expected(n);
  std::iota(expected.begin(), expected.end(), 0.0);
  EXPECT_TRUE(std::equal(v.begin(), v.end(), expected.begin()));
  v.shrink_to_fit();
  v.clear();
  v.shrink_to_fit();  // back below the threshold: every block returned by its own size
  EXPECT_EQ(v.capacity(), 0u);
}

TEST(LargeAllocator, BlocksThatFitShareOneHugePage) {
  if (!HYDTUNE_LARGE_BLOCKS_MAPPED) GTEST_SKIP() << "under the sanitizer every block is new'd";
  // On a thread of its own, so that no block of another test is in the current region.
  std::thread([] {
    LargeAllocator<double> a;
    LargeAllocator<char> c;
    const std::size_t n = 900 * 1024 / sizeof(double);  // the 10 s benchmark's trace
    double* trace = a.allocate(n);
    char* buf = c.allocate(256 * 1024);  // its CSV buffer
    double* more = a.allocate(n);        // does not fit beside them: a region of its own
    EXPECT_EQ(LargeRegionOf(trace), LargeRegionOf(buf));
    EXPECT_EQ(buf, reinterpret_cast<char*>(trace) + 900 * 1024);
    EXPECT_NE(LargeRegionOf(more), LargeRegionOf(trace));
    std::fill(trace, trace + n, 1.0);
    std::fill(buf, buf + 256 * 1024, 'x');
    std::fill(more, more + n, 2.0);
    EXPECT_EQ(trace[n - 1], 1.0);
    EXPECT_EQ(buf[0], 'x');
    EXPECT_EQ(more[0], 2.0);
    // The new region is now the current one; the first goes when its last block does.
    EXPECT_EQ(LargeRegionOf(trace)->refs.load(), 2);
    EXPECT_EQ(LargeRegionOf(more)->refs.load(), 2);
    a.deallocate(trace, n);
    c.deallocate(buf, 256 * 1024);
    a.deallocate(more, n);
    EXPECT_EQ(LargeRegionOf(more)->refs.load(), 1);  // still current, mapped
  }).join();
}

TEST(LargeAllocator, AFreedRegionIsCarvedAgainFromItsStart) {
  if (!HYDTUNE_LARGE_BLOCKS_MAPPED) GTEST_SKIP() << "under the sanitizer every block is new'd";
  std::thread([] {
    LargeAllocator<double> a;
    const std::size_t n = kLargeBlockBytes / sizeof(double) + 1;
    double* p = a.allocate(n);
    for (std::size_t i = 0; i < n; ++i) p[i] = 1.0;
    a.deallocate(p, n);
    double* q = a.allocate(2 * n);  // every block was freed: from the start again
    EXPECT_EQ(q, p);
    // Freed on another thread: the count is shared, so the memory is reused all the same.
    std::thread([&] { a.deallocate(q, 2 * n); }).join();
    double* r = a.allocate(n);
    EXPECT_EQ(r, p);
    double* s = a.allocate(n);  // r is live: s comes after it
    EXPECT_GT(s, r + n - 1);
    s[n - 1] = 3.0;
    EXPECT_EQ(s[n - 1], 3.0);
    a.deallocate(r, n);
    a.deallocate(s, n);
    // Two huge pages and more: a region of its own, which goes to this thread's cache when
    // freed, and is handed out again for the same number of pages.
    const std::size_t m = kHugePageBytes / sizeof(double) + 1;
    double* big = a.allocate(m);
    EXPECT_NE(LargeRegionOf(big), LargeRegionOf(p));
    for (std::size_t i = 0; i < m; ++i) big[i] = 2.0;  // all of it is writable
    EXPECT_EQ(big[m - 1], 2.0);
    a.deallocate(big, m);
    double* again = a.allocate(m - 1);
    EXPECT_EQ(again, big);
    a.deallocate(again, m - 1);
  }).join();
}

TEST(LargeAllocator, AnImpossibleSizeIsBadAlloc) {
  LargeAllocator<double> a;
  EXPECT_THROW(static_cast<void>(a.allocate(SIZE_MAX / sizeof(double))), std::bad_alloc);
}

}  // namespace
}  // namespace hydtune
