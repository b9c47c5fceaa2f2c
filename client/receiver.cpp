#include "client/receiver.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

#include <asio/post.hpp>
#include <spdlog/fmt/fmt.h>
#include <spdlog/spdlog.h>

namespace meshcast::client {

Receiver::Receiver(asio::ip::udp::socket socket, DatagramSink sink, SocketFactory reopen)
    : socket_(std::move(socket)),
      executor_(socket_.get_executor()),
      sink_(std::move(sink)),
      reopen_(std::move(reopen)),
      buffers_(kBatch * kMaxDatagram) {
  count_kernel_drops();
}

void Receiver::count_kernel_drops() {
  socket_.non_blocking(true);
  int one = 1;
  // The kernel then tells, with every datagram, how many it has dropped on this socket.
  if (::setsockopt(socket_.native_handle(), SOL_SOCKET, SO_RXQ_OVFL, &one, sizeof one) != 0) {
    spdlog::debug("SO_RXQ_OVFL unavailable: {}", std::strerror(errno));
  }
}

void Receiver::reopen() {
  if (!reopen_) return;
  asio::post(executor_, [this] {
    if (stopped_) return;
    try {
      auto fresh = reopen_();
      socket_ = std::move(fresh);  // closes the old one: its pending wait ends, aborted
      earlier_sockets_drops_ += socket_drops_;
      socket_drops_ = 0;
      count_kernel_drops();
      reopens_.fetch_add(1, std::memory_order_relaxed);
      reopen_failure_.succeeded();
      do_receive();
    } catch (const std::system_error& e) {
      reopen_failure_.failed(fmt::format("cannot open and join a fresh socket: {}; the old one stays", e.what()));
    }
  });
}

void Receiver::stop() {
  stopped_ = true;
  std::error_code ignored;
  socket_.cancel(ignored);
}

int Receiver::receive_buffer() const {
  asio::socket_base::receive_buffer_size size;
  std::error_code ec;
  socket_.get_option(size, ec);
  return ec ? 0 : size.value();
}

void Receiver::do_receive() {
  socket_.async_wait(asio::ip::udp::socket::wait_read, [this](const std::error_code& error) { on_readable(error); });
}

void Receiver::on_readable(const std::error_code& error) {
  if (stopped_ || error == asio::error::operation_aborted) return;
  if (error) {
    receive_failure_.failed(error.message());
  } else {
    // Drain what is there, a batch at a time, before waiting again.
    for (int round = 0; round < 64 && read_batch() == kBatch; ++round) {
    }
  }
  do_receive();
}

std::size_t Receiver::read_batch() {
  for (std::size_t i = 0; i < kBatch; ++i) {
    iovecs_[i] = {buffers_.data() + i * kMaxDatagram, kMaxDatagram};
    std::memset(&messages_[i], 0, sizeof(mmsghdr));
    messages_[i].msg_hdr.msg_iov = &iovecs_[i];
    messages_[i].msg_hdr.msg_iovlen = 1;
    messages_[i].msg_hdr.msg_control = controls_[i].data();
    messages_[i].msg_hdr.msg_controllen = controls_[i].size();
  }
  const int n = ::recvmmsg(socket_.native_handle(), messages_.data(), kBatch, MSG_DONTWAIT, nullptr);
  if (n <= 0) {
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR)
      receive_failure_.failed(std::strerror(errno));
    return 0;
  }
  receive_failure_.succeeded();
  for (int i = 0; i < n; ++i) {
    msghdr& header = messages_[i].msg_hdr;
    for (cmsghdr* c = CMSG_FIRSTHDR(&header); c != nullptr; c = CMSG_NXTHDR(&header, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        std::memcpy(&socket_drops_, CMSG_DATA(c), sizeof socket_drops_);  // cumulative for the socket
        kernel_drops_.store(earlier_sockets_drops_ + socket_drops_, std::memory_order_relaxed);
      }
    }
    const std::uint8_t* data = buffers_.data() + static_cast<std::size_t>(i) * kMaxDatagram;
    // A truncated datagram goes on as it is; the session counts it as invalid.
    sink_(std::span<const std::uint8_t>(data, messages_[i].msg_len));
  }
  datagrams_.fetch_add(static_cast<std::uint64_t>(n), std::memory_order_relaxed);
  return static_cast<std::size_t>(n);
}

}  // namespace meshcast::client
