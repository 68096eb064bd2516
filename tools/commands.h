#pragma once

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace foeground::tools {

// Thrown by a subcommand for a bad combination of arguments: main() exits with code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Thrown by a subcommand that stopped early on SIGINT after finishing its outputs for the work
// done: main() prints what() as the one line and exits with 130 (128 + SIGINT, what a shell
// reports for a process killed by Ctrl-C, so scripts see the same status either way).
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Each subcommand lives in its own file and registers itself on the top-level app; its
// callback does the work and throws on failure (UsageError -> exit 2, anything else -> exit 1).
void RegisterRun(CLI::App& app);
void RegisterCalibrate(CLI::App& app);
void RegisterSynth(CLI::App& app);
void RegisterEval(CLI::App& app);
void RegisterCompare(CLI::App& app);
void RegisterBench(CLI::App& app);
void RegisterClassify(CLI::App& app);

}  // namespace foeground::tools
