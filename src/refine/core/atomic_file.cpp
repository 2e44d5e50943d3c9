#include "refine/core/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "refine/core/errors.h"

namespace refine {
namespace {

void write_all(int fd, const std::string& bytes, const std::string& path) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw IoError(path + ": cannot write: " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write) {
  // The whole output is formed in memory first: meshes are small next to volumes, and it
  // lets the byte count be verified against what reached the disk.
  std::ostringstream buffer(std::ios::binary);
  write(buffer);
  if (!buffer) throw IoError(path + ": cannot format output");
  const std::string bytes = buffer.str();

  const std::filesystem::path target(path);
  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  std::string tmpl = (dir / ("." + target.filename().string() + ".tmp.XXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0)
    throw IoError(path + ": cannot create a file in " + dir.string() + ": " + std::strerror(errno));
  try {
    write_all(fd, bytes, path);
    if (::fsync(fd) != 0) throw IoError(path + ": cannot flush to disk: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || static_cast<std::size_t>(st.st_size) != bytes.size())
      throw IoError(path + ": written size does not match (disk full?)");
    ::fchmod(fd, 0644);
    if (::close(fd) != 0) {
      throw IoError(path + ": cannot close: " + std::strerror(errno));
    }
  } catch (...) {
    ::close(fd);
    std::remove(tmpl.c_str());
    throw;
  }
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmpl.c_str());
    throw IoError(path + ": cannot replace: " + why);
  }
}

}  // namespace refine
