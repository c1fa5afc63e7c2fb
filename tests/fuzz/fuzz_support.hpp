// Shared by the libFuzzer targets: the input bytes become a file in a scratch folder of this
// process, and the project's own reader reads it. The one-line errors the readers promise
// (InputError, Refusal) are answers; anything else escaping, a crash, a sanitizer report, a leak,
// a hang or an allocation beyond libFuzzer's limit is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "facereg/core/error.hpp"

namespace facereg::fuzz {

// A folder of this process under the system's temporary directory, made once.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("facereg_fuzz_" + std::to_string(getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}
inline void write_file(const std::filesystem::path& path, const std::string& text) {
  write_file(path, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

// Runs `read`; the readers' documented errors end the input quietly.
template <typename Fn>
int expect_answer(const Fn& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const Refusal&) {
  }
  return 0;
}

}  // namespace facereg::fuzz
