#include "client/out_folder_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

namespace meshcast::client {
namespace {

constexpr const char* kLockName = ".meshcast-client.lock";

// The pid the holder wrote into the lock file, for the message.
std::string holder_of(int fd) {
  char text[32] = {};
  const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
  std::string pid(text, n > 0 ? static_cast<std::size_t>(n) : 0);
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid.empty() ? std::string() : " (pid " + pid + ")";
}

// The lock file's descriptor, locked; -1 with *error set if it cannot be.
int lock(const std::string& folder, std::string* error) {
  const std::string path = (std::filesystem::path(folder) / kLockName).string();
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    *error = "cannot open " + path + ": " + std::strerror(errno);
    return -1;
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return fd;
  const int saved = errno;
  *error = saved == EWOULDBLOCK
               ? folder + " is in use by another meshcast-client" + holder_of(fd) + ": give each client its own --out"
               : "cannot lock " + path + ": " + std::strerror(saved);
  ::close(fd);
  return -1;
}

}  // namespace

OutFolderLock OutFolderLock::take(const std::string& folder, std::string* error) {
  const int fd = lock(folder, error);
  if (fd >= 0 && ::ftruncate(fd, 0) == 0) {
    // Only for the message a second client gives: the lock holds without it.
    const std::string pid = std::to_string(::getpid()) + "\n";
    [[maybe_unused]] const ssize_t n = ::pwrite(fd, pid.data(), pid.size(), 0);
  }
  return OutFolderLock(fd);
}

bool OutFolderLock::free(const std::string& folder, std::string* error) {
  const int fd = lock(folder, error);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

OutFolderLock::~OutFolderLock() {
  if (fd_ >= 0) ::close(fd_);
}

}  // namespace meshcast::client
