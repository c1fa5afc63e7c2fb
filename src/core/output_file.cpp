#include "facereg/core/output_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <system_error>

#include "facereg/core/error.hpp"

namespace facereg {
namespace {

namespace fs = std::filesystem;

constexpr const char* kTemporaryMark = ".tmp-";

// The process id in a temporary name of `path` (stem.tmp-<pid>.ext), or 0 when `candidate` is
// not one.
long temporary_owner(const fs::path& path, const fs::path& candidate) {
  const std::string head = path.stem().string() + kTemporaryMark, ext = path.extension().string();
  const std::string name = candidate.filename().string();
  if (name.size() <= head.size() + ext.size() || name.compare(0, head.size(), head) != 0 ||
      name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
    return 0;
  const std::string digits = name.substr(head.size(), name.size() - head.size() - ext.size());
  if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) return 0;
  return std::stol(digits);
}

bool process_alive(long pid) { return pid == getpid() || kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH; }

}  // namespace

std::string temporary_name(const std::string& path) {
  const fs::path p(path);
  return (p.parent_path() / (p.stem().string() + kTemporaryMark + std::to_string(getpid()) + p.extension().string())).string();
}

bool is_temporary_name(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  const size_t at = name.find(kTemporaryMark);
  if (at == std::string::npos) return false;
  const size_t digits = at + std::char_traits<char>::length(kTemporaryMark);
  return digits < name.size() && std::isdigit(static_cast<unsigned char>(name[digits]));
}

void write_atomically(const std::string& path, const std::function<void(const std::string& temporary)>& write) {
  const std::string temporary = temporary_name(path);
  std::error_code ec;
  try {
    write(temporary);
  } catch (const InputError&) {
    fs::remove(temporary, ec);
    throw;
  } catch (const std::exception& e) {
    fs::remove(temporary, ec);
    throw InputError(path + ": cannot write (" + e.what() + ")");
  }
  if (!fs::is_regular_file(temporary, ec)) {
    fs::remove(temporary, ec);
    throw InputError(path + ": cannot write (the writer produced no file)");
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw InputError(path + ": cannot write (" + ec.message() + ")");
  }
}

void write_text_atomically(const std::string& path, const std::string& text) {
  write_atomically(path, [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw InputError(path + ": cannot write");
  });
}

void remove_output(const std::string& path) {
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) throw InputError(path + ": a folder is in the way of this output file");
  fs::remove(p, ec);
  if (ec) throw InputError(path + ": cannot remove the earlier run's file (" + ec.message() + ")");
  const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
  if (!fs::is_directory(dir, ec)) return;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const long owner = temporary_owner(p, entry.path());
    if (owner > 0 && !process_alive(owner)) fs::remove(entry.path(), ec);
  }
}

}  // namespace facereg
