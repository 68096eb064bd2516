#pragma once

namespace foeground {

// A process-wide allocator policy for video processing, which the library never sets itself:
// the application (the `foeground` tool, the microbenchmarks, an embedding program) calls it
// once, early in main(). It asks glibc's malloc to serve blocks up to 32 MB from its heaps
// (mmap threshold) and to keep up to 256 MB of freed memory at a heap's top (trim threshold).
//
// Why: every frame frees and allocates buffers of megabytes (a decoded 1280x720 BGR frame is
// 2.7 MB; pyramids, OpenCV's temporaries). By default glibc hands such blocks out with mmap
// once they pass its adaptive threshold and gives a heap's freed top back to the kernel, so a
// later frame's buffer is fresh pages, each a page fault (a few microseconds on a VM). Measured
// (docs/bench.md, session 33): paper mode's page faults over 1200 frames of the shipped clip
// ~120k -> ~21k, frames/s +1-7 %; `bench`'s peak memory unchanged, `run`'s ~10 MB higher
// (freed blocks stay in the process). Both thresholds are set: setting either one turns off
// glibc's adaptive thresholds and leaves the other at its 128 kB default, which is worse than
// the default policy (1.6M and 0.73M page faults).
//
// Returns true when applied. False, and nothing changed, where the C library is not glibc, or
// when GLIBC_TUNABLES names a glibc.malloc tunable (the user's choice stands).
bool KeepLargeBlocksInTheHeap();

}  // namespace foeground
