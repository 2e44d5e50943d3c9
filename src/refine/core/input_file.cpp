#include "refine/core/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "refine/core/errors.h"

namespace refine {
namespace {

std::string kind_of(mode_t mode) {
  if (S_ISREG(mode)) return {};
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

[[noreturn]] void not_regular(const std::string& path, const std::string& kind) {
  throw IoError(path + ": is " + kind + ", not a regular file");
}

}  // namespace

std::string non_regular_kind(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0)
    throw IoError(path + ": " +
                  (errno == ENOENT ? std::string("no such file or directory")
                                   : std::string(std::strerror(errno))));
  return kind_of(st.st_mode);
}

void require_regular_file(const std::string& path) {
  const std::string kind = non_regular_kind(path);
  if (!kind.empty()) not_regular(path, kind);
}

std::string read_regular_file(const std::string& path, const ChunkCheck& check) {
  require_regular_file(path);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw IoError(path + ": cannot open for reading: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    not_regular(path, kind_of(st.st_mode));
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  std::string text;
  std::vector<char> chunk(std::min<std::size_t>(size, std::size_t{1} << 20));
  try {
    text.reserve(size);
    while (text.size() < size) {
      const ssize_t n = ::read(fd, chunk.data(), std::min(chunk.size(), size - text.size()));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      const std::size_t begin = text.size();
      text.append(chunk.data(), static_cast<std::size_t>(n));
      if (check) check(text, begin, size);
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  const std::size_t got = text.size();
  ::close(fd);
  if (got != size) throw IoError(path + ": read failed (file shrank while being read?)");
  return text;
}

}  // namespace refine
