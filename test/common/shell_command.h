#pragma once
// Running shell commands from tests (the CLI, scripts, installs): quoting, exit code and captured
// output. Header-only and dependency-free, so any test executable can use it without linking a layer.
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

namespace pose_aware_depth {
namespace test_shell {

inline std::string readText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

/// Single-quoted for /bin/sh.
inline std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

struct CommandResult {
  int exit_code = -1;  ///< -1 when the command did not exit normally (killed by a signal)
  std::string output;  ///< stdout and stderr together
};

/// Runs a shell command line with stdout and stderr into `log`, and returns them with the exit code.
inline CommandResult runCommand(const std::string& command, const std::string& log) {
  const int status = std::system((command + " > " + quote(log) + " 2>&1").c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.output = readText(log);
  return r;
}

}  // namespace test_shell
}  // namespace pose_aware_depth
