#include "client/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>

namespace meshcast::client {
namespace {

bool fail(std::string* error, const std::string& what) {
  if (error) *error = what + ": " + std::strerror(errno);
  return false;
}

std::string parent_of(const std::string& path) {
  const auto parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

}  // namespace

std::string temporary_path(const std::string& path) {
  const std::filesystem::path p(path);
  std::string name(".");
  name.append(p.filename().string()).append(".tmp");
  return (p.parent_path() / name).string();
}

bool sync_path(const std::string& path, std::string* error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail(error, path);
  const bool ok = ::fsync(fd) == 0;
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return ok || fail(error, "fsync " + path);
}

bool publish(const std::string& temporary, const std::string& path, std::string* error) {
  if (!sync_path(temporary, error)) return false;
  if (std::rename(temporary.c_str(), path.c_str()) != 0) return fail(error, "rename to " + path);
  // The rename itself is durable only once the directory is.
  return sync_path(parent_of(path), error);
}

bool write_file_atomically(const std::string& path, std::string_view content, std::string* error) {
  const std::string temporary = temporary_path(path);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return fail(error, temporary);
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int saved = errno;
      ::close(fd);
      ::unlink(temporary.c_str());
      errno = saved;
      return fail(error, "write " + temporary);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int saved = errno;
    ::close(fd);
    ::unlink(temporary.c_str());
    errno = saved;
    return fail(error, "fsync " + temporary);
  }
  ::close(fd);
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(temporary.c_str());
    errno = saved;
    return fail(error, "rename to " + path);
  }
  return sync_path(parent_of(path), error);
}

}  // namespace meshcast::client
