#pragma once
// Inputs are regular files (a DICOM series is a directory of them): a FIFO would block the
// reader, a device or /proc file never ends or lies about its size. These checks run before
// any reader opens a path.
#include <string>

namespace refine {

// What the path is when it is not a regular file ("a FIFO", "a directory", ...); empty for a
// regular file. Follows symbolic links. Throws IoError naming `path` if it does not exist.
std::string non_regular_kind(const std::string& path);

// Throws IoError "<path>: is a FIFO, not a regular file" (and so on) unless `path` is a
// regular file.
void require_regular_file(const std::string& path);

// The whole content of a regular file, opened without blocking (O_NONBLOCK) and checked with
// fstat on the open descriptor, so a FIFO swapped in after a check cannot block either.
std::string read_regular_file(const std::string& path);

}  // namespace refine
