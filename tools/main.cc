// The `foeground` command-line tool: one binary, one subcommand per file (COLMAP's exe/ style).
//
// Exit codes: 0 success, 2 usage or argument error, 1 runtime error (unreadable input,
// unwritable output, ...), 130 interrupted by SIGINT. Every error is one line on stderr.
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <stdexcept>

#include <CLI/CLI.hpp>
#include <opencv2/core/utils/logger.hpp>

#include "foeground/core/malloc_policy.h"
#include "foeground/core/one_line.h"
#include "tools/commands.h"

namespace {

using foeground::OneLine;

void PrintError(const char* what) { std::cerr << "foeground: " << OneLine(what) << "\n"; }

}  // namespace

int main(int argc, char** argv) {
  // The allocator policy for frame-sized buffers (core/malloc_policy.h): a process's choice, so
  // the tool makes it, not the library.
  foeground::KeepLargeBlocksInTheHeap();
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
