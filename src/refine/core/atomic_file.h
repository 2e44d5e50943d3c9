#pragma once
// Writing outputs so that a failure never leaves a partial or overwritten file: the content
// goes to a temporary file beside the target, is flushed to disk and checked, then renamed.
#include <functional>
#include <iosfwd>
#include <string>

namespace refine {

// Calls write(stream) on a temporary file in the target's directory (created before write()
// runs: a directory that takes no file fails first), then fsyncs and renames it onto `path`. On any
// failure the temporary file is removed, `path` is left as it was, and IoError is thrown naming
// `path`.
void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write);

// SIGINT, SIGTERM and SIGHUP end the process at once with 128 + the signal (130, 143, 129),
// removing a temporary file being written; existing outputs stay as they were.
void remove_temporary_files_on_signals();

}  // namespace refine
