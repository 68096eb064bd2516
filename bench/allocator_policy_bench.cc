// Not a benchmark: the microbenchmarks run under the allocator policy of the `foeground` tool
// (core/malloc_policy.h), so that their times compare with `foeground bench` and `compare`
// (GSOC-MC's per-frame buffers alone take it from ~200 to ~110 ms a frame at 1280x720). Set
// before main() (benchmark::benchmark_main's), as the tool sets it first thing in its main().
#include "foeground/core/malloc_policy.h"

namespace {

const bool kKeepsLargeBlocks = foeground::KeepLargeBlocksInTheHeap();

}  // namespace
