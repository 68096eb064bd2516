#include "foeground/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace foeground {

void WriteFileAtomic(const std::string& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  // Same folder as the target so rename() is atomic (no cross-filesystem copy). The pid and a
  // counter keep concurrent writers from sharing a temporary.
  static std::atomic<unsigned> counter{0};
  const fs::path target(path);
  const fs::path temp =
      target.parent_path() / ("." + target.filename().string() + "." + std::to_string(getpid()) +
                              "." + std::to_string(counter++) + ".tmp");
  // POSIX calls rather than a stream: each failing step reports its own errno (a stream only
  // says "failed"), and O_EXCL never writes through something already at the temporary's name.
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  auto fail = [&](const std::string& what, int error) {
    ::unlink(temp.c_str());
    throw std::runtime_error(path + ": " + what + " (" + std::strerror(error) + ")");
  };
  for (size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;  // a signal (SIGINT is handled) is not an error
    if (n <= 0) {
      const int error = n < 0 ? errno : EIO;
      ::close(fd);
      fail("write failed", error);
    }
    done += static_cast<size_t>(n);
  }
  // Some filesystems (NFS, quotas) report a failed write only at close.
  if (::close(fd) != 0) fail("write failed", errno);
  std::error_code ec;
  fs::rename(temp, target, ec);
  if (ec) fail("cannot rename into place", ec.value());
}

void WriteFileAtomic(const std::string& path, const std::vector<unsigned char>& bytes) {
  WriteFileAtomic(path,
                  std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

}  // namespace foeground
