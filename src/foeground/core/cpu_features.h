#pragma once

namespace foeground {

// Whether this CPU runs AVX2 code (x86-64 with GCC or Clang; false elsewhere). Asked once, by the
// kernels that have an AVX2 path beside their portable one (LK, the rotation RANSAC's inlier
// count, the ego-motion's de-rotations).
inline bool CpuHasAvx2() {
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
  static const bool have = __builtin_cpu_supports("avx2");
  return have;
#else
  return false;
#endif
}

}  // namespace foeground
