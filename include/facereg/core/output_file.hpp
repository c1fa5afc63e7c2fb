/// Output files that a reader never sees half-written: every file a command writes goes to a
/// temporary name beside it (same folder, so the rename cannot cross filesystems) and is then
/// renamed over the final name. A run killed mid-write leaves at most a temporary, whose name
/// (".tmp-<pid>" before the extension) no reader takes for a result. @file
#pragma once

#include <functional>
#include <string>

namespace facereg {

/// "dir/name.ext" -> "dir/name.tmp-<pid>.ext": the extension stays last because ITK and VTK
/// writers pick their format from it.
std::string temporary_name(const std::string& path);

/// True for a name temporary_name() makes (any process id).
bool is_temporary_name(const std::string& path);

/// Calls write(temporary) and renames the temporary over `path`. When `write` throws or the
/// rename fails the temporary is removed and InputError names `path` (an InputError from
/// `write` passes through as it is).
void write_atomically(const std::string& path, const std::function<void(const std::string& temporary)>& write);

/// write_atomically for text (JSON, HTML, CSV, Markdown).
void write_text_atomically(const std::string& path, const std::string& text);

/// Removes `path` and the temporaries of it left by interrupted runs (processes no longer
/// alive), so that a run never leaves an earlier run's result beside its own. Absent is fine;
/// present and not removable is an InputError naming the file.
void remove_output(const std::string& path);

}  // namespace facereg
