// One client per --out folder: two that share one number, prune and rename over each other's
// snapshots (and their fixed temporary names). Each takes an flock on a hidden file in the
// folder for its lifetime; the kernel drops it when the process ends, however it ends.
#pragma once

#include <string>

namespace meshcast::client {

class OutFolderLock {
 public:
  // Takes the lock on `folder` (which exists); *error says why not, naming the holder's pid.
  static OutFolderLock take(const std::string& folder, std::string* error);
  // Whether a lock could be taken now, without keeping it (--check).
  static bool free(const std::string& folder, std::string* error);

  OutFolderLock(OutFolderLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
  OutFolderLock& operator=(OutFolderLock&&) = delete;
  ~OutFolderLock();
  bool held() const { return fd_ >= 0; }

 private:
  explicit OutFolderLock(int fd) : fd_(fd) {}
  int fd_;
};

}  // namespace meshcast::client
