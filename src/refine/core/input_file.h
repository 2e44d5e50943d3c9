#pragma once
// Inputs are regular files (a DICOM series is a directory of them): a FIFO would block the
// reader, a device or /proc file never ends or lies about its size. These checks run before
// any reader opens a path.
#include <cstdint>
#include <functional>
#include <string>

namespace refine {

// What the path is when it is not a regular file ("a FIFO", "a directory", ...); empty for a
// regular file. Follows symbolic links. Throws IoError naming `path` if it does not exist.
std::string non_regular_kind(const std::string& path);

// Throws IoError "<path>: is a FIFO, not a regular file" (and so on) unless `path` is a
// regular file.
void require_regular_file(const std::string& path);

// Called after each chunk a read appends: `text` holds the file up to the chunk's end, the chunk
// starts at `chunk_begin`, the file has `file_size` bytes. It may throw to end the read early.
using ChunkCheck =
    std::function<void(const std::string& text, std::size_t chunk_begin, std::uintmax_t file_size)>;

// The whole content of a regular file, opened without blocking (O_NONBLOCK) and checked with
// fstat on the open descriptor, so a FIFO swapped in after a check cannot block either. Read in
// chunks into reserved (untouched) memory, so a `check` that refuses the first chunks of a
// huge or sparse file costs only what was read.
std::string read_regular_file(const std::string& path, const ChunkCheck& check = {});

}  // namespace refine
