// Guards sd_notify: one datagram per message to a path or abstract NOTIFY_SOCKET, never blocking on a full queue, a
// no-op without a manager.
#include "common/sd_notify.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

// A datagram socket standing in for the service manager, bound to `name` (a leading '@' is
// an abstract name) and exported as NOTIFY_SOCKET for the test's duration.
class NotifySocket {
 public:
  explicit NotifySocket(const std::string& name) : name_(name) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::memcpy(addr.sun_path, name.data(), name.size());
    if (name[0] == '@') addr.sun_path[0] = '\0';
    else unlink(name.c_str());
    const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + name.size());
    EXPECT_EQ(bind(fd_, reinterpret_cast<const sockaddr*>(&addr), len), 0) << std::strerror(errno);
    setenv("NOTIFY_SOCKET", name.c_str(), 1);
  }
  ~NotifySocket() {
    unsetenv("NOTIFY_SOCKET");
    close(fd_);
    if (name_[0] != '@') unlink(name_.c_str());
  }
  // Every datagram waiting, oldest first.
  std::vector<std::string> drain() const {
    std::vector<std::string> out;
    char buf[512];
    for (ssize_t n; (n = recv(fd_, buf, sizeof buf, MSG_DONTWAIT)) >= 0;)
      out.emplace_back(buf, static_cast<std::size_t>(n));
    return out;
  }

 private:
  std::string name_;
  int fd_ = -1;
};

TEST(SdNotify, SendsEachMessageAsOneDatagram) {
  NotifySocket manager(::testing::TempDir() + "meshcast-notify-" + std::to_string(getpid()));
  meshcast::common::notify_ready();
  meshcast::common::notify_status("joined 239.0.0.1");
  meshcast::common::notify_watchdog();
  meshcast::common::notify_stopping();
  EXPECT_EQ(manager.drain(),
            (std::vector<std::string>{"READY=1", "STATUS=joined 239.0.0.1", "WATCHDOG=1", "STOPPING=1"}));
}

TEST(SdNotify, AbstractSocketName) {
  NotifySocket manager("@meshcast-notify-test-" + std::to_string(getpid()));
  meshcast::common::notify_reloading();
  EXPECT_EQ(manager.drain(), std::vector<std::string>{"RELOADING=1"});
}

// libsystemd's sd_notify blocks once the manager's queue is full (10 datagrams by default);
// these return, and the oldest messages are the ones kept.
TEST(SdNotify, AManagerThatNeverReadsNeverBlocksTheSender) {
  NotifySocket manager(::testing::TempDir() + "meshcast-notify-full-" + std::to_string(getpid()));
  for (int i = 0; i < 1000; ++i) meshcast::common::notify_status(std::to_string(i));
  const auto got = manager.drain();
  ASSERT_FALSE(got.empty());
  EXPECT_LT(got.size(), 1000u);
  EXPECT_EQ(got.front(), "STATUS=0");
}

TEST(SdNotify, NoManagerIsANoOp) {
  unsetenv("NOTIFY_SOCKET");
  meshcast::common::notify_ready();
  setenv("NOTIFY_SOCKET", "relative/path", 1);  // neither absolute nor abstract: ignored
  meshcast::common::notify_ready();
  unsetenv("NOTIFY_SOCKET");
  EXPECT_FALSE(meshcast::common::watchdog_interval());
}

}  // namespace
