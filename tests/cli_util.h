#pragma once

// Running the built `foeground` binary from the CLI tests (FOEGROUND_CLI is its path, set by
// foeground_cli_test() in tests/CMakeLists.txt).

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace foeground::cli_test {

struct CommandResult {
  int exit_code = -1;
  std::string stdout_text, stderr_text;
};

inline std::string Slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `foeground ARGS` through the shell and returns its exit code and both output streams.
// ctest runs every test case as a process of its own, so the pid makes the capture files unique.
inline CommandResult RunCli(const std::string& args) {
  const std::filesystem::path base =
      std::filesystem::temp_directory_path() / ("foeground_cli_" + std::to_string(getpid()));
  const std::string out = base.string() + ".out", err = base.string() + ".err";
  const std::string cmd = std::string(FOEGROUND_CLI) + " " + args + " > " + out + " 2> " + err;
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.stdout_text = Slurp(out);
  r.stderr_text = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

}  // namespace foeground::cli_test
