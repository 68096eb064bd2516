#include "foeground/core/malloc_policy.h"

#include <cstdlib>
#include <cstring>

#include <gtest/gtest.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#if defined(__SANITIZE_ADDRESS__)
#define FOEGROUND_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FOEGROUND_ASAN 1
#endif
#endif

namespace foeground {
namespace {

// The user's malloc tunables win: nothing is set, and it says so.
TEST(MallocPolicy, LeavesTheUsersTunablesAlone) {
  setenv("GLIBC_TUNABLES", "glibc.malloc.arena_max=2", 1);
  EXPECT_FALSE(KeepLargeBlocksInTheHeap());
  unsetenv("GLIBC_TUNABLES");
}

#if defined(__GLIBC__) && !defined(FOEGROUND_ASAN)
// After the policy, a frame-sized block comes from the heap, not from mmap (mallinfo2's hblkhd
// counts the bytes in mmapped blocks): the block a frame frees is the next frame's, no fresh
// pages. Under glibc's default a first 8 MB block is mmapped (threshold 128 kB, adaptive only
// after a mmapped block is freed). Not under ASan, whose allocator is not glibc's.
TEST(MallocPolicy, FrameSizedBlocksComeFromTheHeap) {
  unsetenv("GLIBC_TUNABLES");
  ASSERT_TRUE(KeepLargeBlocksInTheHeap());
  const size_t before = mallinfo2().hblkhd;
  constexpr size_t kFrame = 8u << 20;
  void* p = std::malloc(kFrame);
  ASSERT_NE(p, nullptr);
  std::memset(p, 1, kFrame);
  EXPECT_LT(mallinfo2().hblkhd, before + kFrame);
  std::free(p);
}
#endif

}  // namespace
}  // namespace foeground
