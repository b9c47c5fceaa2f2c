#include "common/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

namespace meshcast::common {
namespace {

bool fail(std::string* error, const std::string& what) {
  if (error) *error = what + ": " + std::strerror(errno);
  return false;
}

std::string parent_of(const std::string& path) {
  const auto parent = std::filesystem::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

// Closes fd (if open) and removes the temporary file, keeping the errno that made the write fail.
bool abandon(int fd, const std::string& temporary, std::string* error, const std::string& what) {
  const int saved = errno;
  if (fd >= 0) ::close(fd);
  ::unlink(temporary.c_str());
  errno = saved;
  return fail(error, what);
}

}  // namespace

std::string temporary_path(const std::string& path) {
  const std::filesystem::path p(path);
  std::string name(".");
  name.append(p.filename().string()).append(".tmp");
  return (p.parent_path() / name).string();
}

bool same_file(const std::string& a, const std::string& b) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  auto resolved = [](const std::string& path) {
    std::error_code error;
    const auto full = fs::weakly_canonical(fs::absolute(path, error), error);
    return error ? fs::path(path) : full;
  };
  return resolved(a) == resolved(b);
}

std::string unwritable_file(const std::string& path) {
  const std::filesystem::path p(path);
  std::error_code ec;
  const auto status = std::filesystem::status(p, ec);
  if (std::filesystem::is_directory(status)) return "a folder, not a file";
  // The rename that publishes a file would put a plain file in its place: -o /dev/null once
  // replaced /dev/null.
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    return path + " is not a regular file (a device, a FIFO or a socket: the write would replace it)";
  const auto folder = p.parent_path();
  if (!folder.empty() && !std::filesystem::is_directory(folder, ec)) return "no such folder: " + folder.string();
  const std::string in = folder.empty() ? "." : folder.string();
  if (::access(in.c_str(), W_OK | X_OK) != 0) return "cannot write in " + in;
  // access() grants root everything, even where no file can be made (/proc, /sys): a trial
  // temporary, as write_file_atomically makes, tells.
  std::string trial = temporary_path(path) + "-check-XXXXXX";
  const int fd = ::mkostemp(trial.data(), O_CLOEXEC);
  if (fd < 0) return "cannot write in " + in + ": " + std::strerror(errno);
  ::close(fd);
  ::unlink(trial.c_str());
  return "";
}

bool sync_path(const std::string& path, std::string* error) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail(error, "cannot open " + path);
  const bool ok = ::fsync(fd) == 0;
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return ok || fail(error, "cannot fsync " + path);
}

bool publish(const std::string& temporary, const std::string& path, std::string* error) {
  if (!sync_path(temporary, error)) return false;
  if (std::rename(temporary.c_str(), path.c_str()) != 0)
    return fail(error, "cannot rename " + temporary + " to " + path);
  // The rename itself is durable only once the directory is.
  return sync_path(parent_of(path), error);
}

namespace {
constexpr std::string_view kUniqueSuffix = "-XXXXXX";  // mkostemp's template
}  // namespace

bool write_file_atomically(const std::string& path, std::string_view content, std::string* error,
                           Durability durability) {
  const bool synced = durability == Durability::synced;
  std::string temporary = temporary_path(path).append(kUniqueSuffix);
  const int fd = ::mkostemp(temporary.data(), O_CLOEXEC);
  if (fd < 0) return fail(error, "cannot create a file beside " + path);
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      return abandon(fd, temporary, error, "cannot write " + path);
    }
    done += static_cast<std::size_t>(n);
  }
  // mkostemp makes the file 0600; these files are for other readers too.
  if (::fchmod(fd, 0644) != 0) return abandon(fd, temporary, error, "cannot chmod " + temporary);
  if (synced && ::fsync(fd) != 0) return abandon(fd, temporary, error, "cannot fsync " + temporary);
  if (::close(fd) != 0) return abandon(-1, temporary, error, "cannot write " + path);
  if (std::rename(temporary.c_str(), path.c_str()) != 0)
    return abandon(-1, temporary, error, "cannot rename " + temporary + " to " + path);
  return !synced || sync_path(parent_of(path), error);
}

std::size_t remove_stale_temporaries(const std::string& path, std::chrono::seconds min_age) {
  namespace fs = std::filesystem;
  const std::string prefix = fs::path(temporary_path(path)).filename().string() + "-";
  const auto cutoff = fs::file_time_type::clock::now() - min_age;
  std::size_t removed = 0;
  std::error_code ec;
  // increment(ec), not ++: a directory that changes or fails under the scan ends it, never throws.
  for (fs::directory_iterator it(parent_of(path), ec), end; !ec && it != end; it.increment(ec)) {
    const auto& entry = *it;
    const std::string name = entry.path().filename().string();
    if (name.size() != prefix.size() + kUniqueSuffix.size() - 1 || !name.starts_with(prefix)) continue;
    std::error_code entry_ec;
    if (!entry.is_regular_file(entry_ec) || entry.last_write_time(entry_ec) > cutoff || entry_ec) continue;
    if (fs::remove(entry.path(), entry_ec)) ++removed;
  }
  return removed;
}

}  // namespace meshcast::common
