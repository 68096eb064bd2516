// The `foeground` command-line tool: one binary, one subcommand per file (COLMAP's exe/ style).
//
// Exit codes: 0 success, 2 usage or argument error, 1 runtime error (unreadable input,
// unwritable output, ...), 130 interrupted by SIGINT. Every error is one line on stderr.
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <stdexcept>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "foeground/core/one_line.h"
#include "tools/commands.h"

namespace {

using foeground::OneLine;

void PrintError(const char* what) { std::cerr << "foeground: " << OneLine(what) << "\n"; }

// Every frame frees and allocates buffers of megabytes: the decoded frame (2.7 MB at 1280x720
// BGR), pyramids and their derivatives after a reset, OpenCV's temporaries. glibc by default
// serves such blocks with mmap once they pass its (adaptive) threshold and gives the freed top
// of a heap back to the kernel, so a later frame's buffer is fresh pages, each a page fault:
// 70-100 a frame in paper mode on the shipped clip, a few microseconds each on a VM. Keeping
// large blocks in the heap and the freed memory in the process took paper mode's page faults
// from ~120k to ~21k over 1200 frames; the buffers are reused, so `bench`'s peak resident memory
// did not change (1280x720 and 1920x1080), `run`'s grew by ~10 MB (its writer's freed blocks
// stay; docs/bench.md, session 33). A process-wide policy, so the tool sets it and the library
// does not. GLIBC_TUNABLES naming a
// glibc.malloc tunable leaves the user's choice alone.
void KeepLargeBlocksInTheHeap() {
#if defined(__GLIBC__)
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, "glibc.malloc.") != nullptr) return;
  // Both: setting either one turns off glibc's adaptive thresholds, leaving the other at its
  // 128 kB default (measured, as GLIBC_TUNABLES: the trim threshold alone 1.6M page faults, the
  // mmap threshold alone 0.73M). 32 MB is the largest mmap threshold glibc accepts on 64-bit.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
#endif
}

}  // namespace

int main(int argc, char** argv) {
  KeepLargeBlocksInTheHeap();
  // FFmpeg logs decoder complaints (a truncated file, a corrupt macroblock) straight to stderr,
  // many lines per frame; the tool reports such problems itself, in one line. 8 = AV_LOG_FATAL.
  // A user who wants FFmpeg's view sets the variable (or OPENCV_FFMPEG_DEBUG) themselves.
  setenv("OPENCV_FFMPEG_LOGLEVEL", "8", /*overwrite=*/0);
  // OpenCV's own warnings ("[ WARN:0@0.1] ...") would likewise interleave with the one-line
  // messages; OPENCV_LOG_LEVEL still overrides.
  if (std::getenv("OPENCV_LOG_LEVEL") == nullptr) {
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  }
  CLI::App app{"foeground: moving-object detection from a camera on a moving vehicle"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("foeground ") + FOEGROUND_VERSION);
  // Subcommands, in the order --help lists them.
  foeground::tools::RegisterRun(app);
  foeground::tools::RegisterCalibrate(app);
  foeground::tools::RegisterSynth(app);
  foeground::tools::RegisterEval(app);
  foeground::tools::RegisterCompare(app);
  foeground::tools::RegisterBench(app);
  foeground::tools::RegisterClassify(app);
  // After the subcommands: CLI11 copies a parent's footer into subcommands made after it.
  app.footer(
      "Examples:\n"
      "  foeground run data/udacity-highway/test_video.mp4 \\\n"
      "      --calib data/udacity-highway/calib.yaml --out out/udacity\n"
      "  foeground run --help\n"
      "\n"
      "Exit codes: 0 success, 2 usage error, 1 runtime error, 130 interrupted (Ctrl-C).\n"
      "Each subcommand has a page docs/<subcommand>.md; README.md \"Usage\" lists them all.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --version
  } catch (const CLI::ParseError& e) {
    // One line, then a pointer to --help (CLI11's own message may be multi-line).
    std::cerr << "foeground: " << OneLine(e.what()) << " (see --help)\n";
    return 2;
  } catch (const foeground::tools::UsageError& e) {
    PrintError(e.what());
    return 2;
  } catch (const foeground::tools::Interrupted& e) {
    PrintError(e.what());
    return 130;
  } catch (const std::invalid_argument& e) {
    PrintError(e.what());
    return 2;
  } catch (const std::exception& e) {
    PrintError(e.what());
    return 1;
  } catch (...) {
    std::cerr << "foeground: internal error: unknown exception\n";
    return 1;
  }
  return 0;
}
