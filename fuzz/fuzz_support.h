#pragma once
// Shared by the libFuzzer targets (fuzz_*.cpp): the readers take paths, so each input is written to
// one scratch file per process first. Every target has the same contract with the code it drives:
// any input may be refused with pose_aware_depth::InputError (or return a problem), nothing else may
// happen: no crash, no sanitizer report, no other exception, no allocation beyond libFuzzer's limit.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace padepth_fuzz {

/// Writes the input to <temp>/padepth_fuzz_<pid><suffix> (the same file for every input of this
/// process) and returns its path. The file is removed at exit.
inline std::string writeInput(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  static const std::string path = [&] {
    const char* shm = "/dev/shm";  // a RAM file system where there is one: no disk writes per input
    std::error_code ec;
    const std::filesystem::path dir =
        std::filesystem::is_directory(shm, ec) ? std::filesystem::path(shm) : std::filesystem::temp_directory_path();
    static std::string p = (dir / ("padepth_fuzz_" + std::to_string(::getpid()) + suffix)).string();
    std::atexit([] { std::remove(p.c_str()); });
    return p;
  }();
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  f.close();
  return path;
}

/// A property of the code under test was broken: stop with a report (libFuzzer saves the input).
[[noreturn]] inline void broken(const char* what) {
  std::fprintf(stderr, "fuzz property broken: %s\n", what);
  std::abort();
}

}  // namespace padepth_fuzz
