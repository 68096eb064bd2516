// Not a benchmark: the microbenchmarks run under the allocator policy of the `foeground` tool
// (core/malloc_policy.h), so that their times compare with `foeground bench` and `compare`
// (where GSOC-MC runs 1.4-1.8x faster under it: docs/bench.md, session 33). Set before main()
// (benchmark::benchmark_main's), as the tool sets it first thing in its main().
#include "foeground/core/malloc_policy.h"

namespace {

const bool kKeepsLargeBlocks = foeground::KeepLargeBlocksInTheHeap();

}  // namespace
