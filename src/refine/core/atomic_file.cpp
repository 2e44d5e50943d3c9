#include "refine/core/atomic_file.h"

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <ostream>
#include <streambuf>
#include <vector>

#include "refine/core/errors.h"

namespace refine {
namespace {

// The temporary file being written, for the signal handler: unlink() is async-signal-safe.
char pending_tmp[PATH_MAX];
volatile std::sig_atomic_t pending = 0;

extern "C" void remove_pending_and_exit(int sig) {
  if (pending) ::unlink(pending_tmp);
  ::_exit(128 + sig);
}

void set_pending(const std::string& tmp) {
  pending = 0;
  std::snprintf(pending_tmp, sizeof pending_tmp, "%s", tmp.c_str());
  pending = 1;
}

// The bytes go to the file through a 1 MB buffer and are counted; a failed write() keeps its
// errno. Formed in memory first, a 5M-triangle output was copied three times (the stream's
// growth, then str()) and held 0.5 GB more at the run's peak.
class FileBuffer : public std::streambuf {
 public:
  explicit FileBuffer(int fd) : fd_(fd), buffer_(std::size_t{1} << 20) { reset(); }
  std::size_t written() const { return written_; }
  int error() const { return error_; }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  void reset() { setp(buffer_.data(), buffer_.data() + buffer_.size()); }
  bool drain() {
    const char* p = pbase();
    std::size_t left = static_cast<std::size_t>(pptr() - pbase());
    while (left > 0) {
      const ssize_t n = ::write(fd_, p, left);
      if (n < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
        return false;
      }
      p += n;
      left -= static_cast<std::size_t>(n);
      written_ += static_cast<std::size_t>(n);
    }
    reset();
    return true;
  }

  int fd_;
  std::vector<char> buffer_;
  std::size_t written_ = 0;
  int error_ = 0;
};

}  // namespace

void write_file_atomically(const std::string& path,
                           const std::function<void(std::ostream&)>& write) {
  const std::filesystem::path target(path);
  std::filesystem::path dir = target.parent_path();
  if (dir.empty()) dir = ".";
  // A short name of its own, so that it fits wherever the target's name does.
  std::string tmpl = (dir / ".refine-mesh-XXXXXX.tmp").string();
  // Signals wait while the file is created and registered: one arriving in between would
  // leave the file behind.
  sigset_t block, previous;
  sigemptyset(&block);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&block, sig);
  ::pthread_sigmask(SIG_BLOCK, &block, &previous);
  const int fd = ::mkstemps(tmpl.data(), 4);
  if (fd >= 0) set_pending(tmpl);
  ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  if (fd < 0)
    throw IoError(path + ": cannot create a file in " + dir.string() + ": " + std::strerror(errno));
  bool open = true;
  try {
    FileBuffer file(fd);
    std::ostream out(&file);
    write(out);
    out.flush();
    if (file.error() != 0) throw IoError(path + ": cannot write: " + std::strerror(file.error()));
    if (!out) throw IoError(path + ": cannot format output");
    if (::fsync(fd) != 0) throw IoError(path + ": cannot flush to disk: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0 || static_cast<std::size_t>(st.st_size) != file.written())
      throw IoError(path + ": written size does not match (disk full?)");
    ::fchmod(fd, 0644);
    open = false;  // close() is called once, whatever it returns
    if (::close(fd) != 0) throw IoError(path + ": cannot close: " + std::strerror(errno));
  } catch (...) {
    if (open) ::close(fd);
    std::remove(tmpl.c_str());
    pending = 0;
    throw;
  }
  if (std::rename(tmpl.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmpl.c_str());
    pending = 0;
    throw IoError(path + ": cannot replace: " + why);
  }
  pending = 0;
  // The rename itself reaches the disk only with the directory.
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

void remove_temporary_files_on_signals() {
  struct sigaction action {};
  action.sa_handler = remove_pending_and_exit;
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &action, nullptr);
}

}  // namespace refine
