// padepth: the one command-line front end of pose_aware_depth. Each verb lives in its own
// cmd_<verb>.cpp and registers itself; this file only dispatches and turns errors into exit codes.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "cli.h"
#include "pose_aware_depth/core/base/error.h"
#include "pose_aware_depth/core/base/stop_signals.h"

namespace {
void printVerbs(std::ostream& o) {
  o << "usage: padepth <verb> [flags]   (padepth <verb> --help documents each verb)\n\nverbs:\n";
  for (const auto& kv : pose_aware_depth::cli::verbs()) {
    std::string left = "  " + kv.first;
    o << left << std::string(left.size() < 14 ? 14 - left.size() : 1, ' ') << kv.second.summary << "\n";
  }
}
}  // namespace

int main(int argc, char** argv) {
  using namespace pose_aware_depth;
  if (argc < 2) {
    printVerbs(std::cerr);
    return 2;
  }
  const std::string verb = argv[1];
  if (verb == "--help" || verb == "-h" || verb == "help") {
    printVerbs(std::cout);
    return 0;
  }
  if (verb == "--version") {
    std::cout << "padepth " << PADEPTH_VERSION << "\n";
    return 0;
  }
  const auto it = cli::verbs().find(verb);
  if (it == cli::verbs().end()) {
    std::cerr << "padepth: unknown verb '" << verb << "'\n\n";
    printVerbs(std::cerr);
    return 2;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  try {
    return it->second.run(args);
  } catch (const cli::UsageError& e) {
    std::cerr << "padepth " << verb << ": " << e.what() << "\n(see: padepth " << verb << " --help)\n";
    return 2;
  } catch (const OutputRefusedError& e) {
    // A usage problem: the user picks another output; nothing was written.
    std::cerr << "padepth " << verb << ": " << e.what() << "\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "padepth " << verb << ": " << e.what() << "\n";
    return 1;
  } catch (const StopRequested& e) {
    std::cerr << "padepth " << verb << ": " << e.what() << "\n";
    return 128 + e.signal();
  } catch (const std::exception& e) {
    std::cerr << "padepth " << verb << ": error: " << e.what() << "\n";
    return 1;
  }
}
