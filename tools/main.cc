// The `foeground` command-line tool: one binary, one subcommand per file (COLMAP's exe/ style).
//
// Exit codes: 0 success, 2 usage or argument error, 1 runtime error (unreadable input,
// unwritable output, ...). Every error is one line on stderr.
#include <cstdio>
#include <exception>
#include <iostream>
#include <stdexcept>

#include <CLI/CLI.hpp>

#include "tools/commands.h"

int main(int argc, char** argv) {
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
  try {
    app.parse(argc, argv);
  } catch (const CLI::Success& e) {
    return app.exit(e);  // --help, --version
  } catch (const CLI::ParseError& e) {
    // One line, then a pointer to --help (CLI11's own message may be multi-line).
    std::cerr << "foeground: " << e.what() << " (see --help)\n";
    return 2;
  } catch (const foeground::tools::UsageError& e) {
    std::cerr << "foeground: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "foeground: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "foeground: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
