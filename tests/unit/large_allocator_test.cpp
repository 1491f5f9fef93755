// LargeAllocator: huge-page-advised mappings for large blocks, operator new below the threshold.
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

TEST(LargeAllocator, LargeBlocksAreHugePageAlignedAndHoldTheirData) {
  LargeAllocator<double> a;
  const std::size_t n = 3 * kHugePageBytes / sizeof(double) + 17;  // spans four huge pages
  double* p = a.allocate(n);
  if (HYDTUNE_LARGE_BLOCKS_MAPPED) {
    EXPECT_EQ(reinterpret_cast<std::uintptr_t>(p) % kHugePageBytes, 0u);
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

TEST(LargeAllocator, AFreedBlockIsReusedForTheSameNumberOfHugePagesOnly) {
  if (!HYDTUNE_LARGE_BLOCKS_MAPPED) GTEST_SKIP() << "under the sanitizer every block is new'd";
  LargeAllocator<double> a;
  const std::size_t n = kLargeBlockBytes / sizeof(double) + 1;  // one huge page
  double* p = a.allocate(n);
  for (std::size_t i = 0; i < n; ++i) p[i] = 1.0;
  a.deallocate(p, n);
  double* q = a.allocate(n / 2 + kLargeBlockBytes / sizeof(double) / 2);  // the same page count
  EXPECT_EQ(q, p);
  // Two huge pages: not the cached one-page block.
  const std::size_t m = kHugePageBytes / sizeof(double) + 1;
  double* r = a.allocate(m);
  EXPECT_NE(r, q);
  for (std::size_t i = 0; i < m; ++i) r[i] = 2.0;  // all of it is writable
  EXPECT_EQ(r[m - 1], 2.0);
  a.deallocate(r, m);
  a.deallocate(q, n / 2 + kLargeBlockBytes / sizeof(double) / 2);
  // A block freed on another thread is that thread's to reuse or unmap.
  double* s = a.allocate(n);
  std::thread([&] { a.deallocate(s, n); }).join();
  double* t = a.allocate(n);
  t[n - 1] = 3.0;
  EXPECT_EQ(t[n - 1], 3.0);
  a.deallocate(t, n);
}

TEST(LargeAllocator, AnImpossibleSizeIsBadAlloc) {
  LargeAllocator<double> a;
  EXPECT_THROW(static_cast<void>(a.allocate(SIZE_MAX / sizeof(double))), std::bad_alloc);
}

}  // namespace
}  // namespace hydtune
