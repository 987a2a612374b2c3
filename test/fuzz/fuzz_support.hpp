// Shared by the libFuzzer targets (test/fuzz/): the loaders under test read files, so each input
// is written to a file in a private temporary folder first. The contract every target checks:
// bad input gives a runtime::ConfigError (the documented error, exit 2 in the programs) or a
// defined result, never a crash, a hang, undefined behaviour or another exception.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace hil::fuzz {

// The target's own folder: $TMPDIR/hil-fuzz-<name>-<pid> (removed at exit).
inline const std::filesystem::path& work_dir(const char* name) {
  static const std::filesystem::path dir = [name] {
    std::filesystem::path d =
        std::filesystem::temp_directory_path() / (std::string("hil-fuzz-") + name + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    static const std::filesystem::path to_remove = d;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(to_remove, ec);
    });
    return d;
  }();
  return dir;
}

// Writes the input to `dir/file_name` and returns the path.
inline std::filesystem::path write_input(const std::filesystem::path& dir, const char* file_name,
                                         const std::uint8_t* data, std::size_t size) {
  std::filesystem::path p = dir / file_name;
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  if (std::fclose(f) != 0) std::abort();
  return p;
}

}  // namespace hil::fuzz
