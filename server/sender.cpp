#include "server/sender.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <system_error>

#include <asio/post.hpp>
#include <spdlog/spdlog.h>

namespace meshcast::server {
namespace {

std::size_t largest_datagram(const Carousel& carousel) {
  std::size_t largest = 0;
  for (const auto& d : carousel.cycle()) largest = std::max(largest, d.size());
  return largest;
}

}  // namespace

std::shared_ptr<Sender> Sender::create(asio::io_context& io, asio::ip::udp::socket socket,
                                       std::shared_ptr<const Carousel> carousel, const SenderSettings& settings,
                                       std::function<void()> on_finished, SocketFactory reopen) {
  return std::shared_ptr<Sender>(
      new Sender(io, std::move(socket), std::move(carousel), settings, std::move(on_finished), std::move(reopen)));
}

Sender::Sender(asio::io_context& io, asio::ip::udp::socket socket, std::shared_ptr<const Carousel> carousel,
               const SenderSettings& settings, std::function<void()> on_finished, SocketFactory reopen)
    : socket_(std::move(socket)),
      timer_(io),
      carousel_(std::move(carousel)),
      settings_(settings),
      on_finished_(std::move(on_finished)),
      reopen_(std::move(reopen)),
      reopened_at_(std::chrono::steady_clock::now()),
      pacer_(settings.rate_bps,
             settings.burst_bytes != 0
                 ? settings.burst_bytes
                 : default_burst_bytes(settings.rate_bps, largest_datagram(*carousel_) + settings.header_overhead),
             settings.header_overhead, Pacer::Clock::now(), settings.catch_up),
      rng_(settings.seed),
      drop_(std::clamp(settings.drop, 0.0, 1.0)),
      send_failure_("[" + settings.name + "] send", "sending again", std::chrono::minutes(1)) {
  for (std::size_t i = 0; i < kBatch; ++i) {
    messages_[i].msg_hdr.msg_iov = &iovecs_[i];
    messages_[i].msg_hdr.msg_iovlen = 1;
  }
}

void Sender::start() {
  if (!stopped_ || finished() || carousel_->cycle().empty()) return;
  stopped_ = false;
  do_send();
}

void Sender::stop() {
  stopped_ = true;
  timer_.cancel();
}

void Sender::advance() {
  if (++next_ == carousel_->cycle().size()) {
    next_ = 0;
    ++stats_.cycles;
  }
}

void Sender::do_send() {
  if (stopped_) return;
  const auto& cycle = carousel_->cycle();
  const auto now = Pacer::Clock::now();
  // Everything the bucket allows now goes out, in sendmmsg batches of kBatch.
  std::size_t sent_now = 0;
  std::size_t batch = 0;
  while (sent_now < 4 * kBatch && !finished() && pacer_.try_send(cycle[next_].size(), now)) {
    const auto& datagram = cycle[next_];
    if (settings_.drop > 0 && drop_(rng_)) {
      ++stats_.dropped;
    } else {
      iovecs_[batch].iov_base = const_cast<std::uint8_t*>(datagram.data());
      iovecs_[batch].iov_len = datagram.size();
      if (++batch == kBatch) {
        flush(batch);
        batch = 0;
      }
    }
    ++sent_now;
    advance();
  }
  flush(batch);
  if (finished()) {
    stopped_ = true;
    // Posted: start() may get here at once, before the daemon has armed its signals and timers.
    if (on_finished_) asio::post(timer_.get_executor(), on_finished_);
    return;
  }
  auto self = shared_from_this();
  if (sent_now == 4 * kBatch) {
    // Still behind: let other channels and signals in, then carry on at once.
    asio::post(timer_.get_executor(), [self] { self->do_send(); });
    return;
  }
  // Sleep until a burst's worth is there, not until the next datagram may go: fewer timer
  // wake-ups is what keeps the CPU low at 10 Mbit/s.
  const std::uint64_t next_wire = cycle[next_].size() + settings_.header_overhead;
  timer_.expires_at(now + pacer_.wait_for_tokens(std::max(next_wire, pacer_.burst_bytes()), now));
  timer_.async_wait([self](const std::error_code& ec) {
    if (!ec) self->do_send();
  });
}

void Sender::flush(std::size_t count) {
  std::size_t done = 0;
  while (done < count) {
    const int n = ::sendmmsg(socket_.native_handle(), &messages_[done], static_cast<unsigned>(count - done), 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      // A refused datagram (ENOBUFS, ENETUNREACH while an interface flaps) is skipped, not fatal.
      ++stats_.send_errors;
      send_failure_.failed(std::strerror(errno));
      ++done;
      reopen_if_due();
      continue;
    }
    send_failure_.succeeded();
    for (int i = 0; i < n; ++i) {
      ++stats_.datagrams;
      stats_.bytes += iovecs_[done + static_cast<std::size_t>(i)].iov_len;
    }
    done += static_cast<std::size_t>(n);
  }
}

// While sends fail, a fresh socket once a second: it finds the interface by its name or
// address again. One that cannot be opened yet (the interface is still missing) waits for
// the next second; the failures and the recovery are logged by send_failure_.
void Sender::reopen_if_due() {
  const auto now = std::chrono::steady_clock::now();
  if (!reopen_ || now - reopened_at_ < kReopenEvery) return;
  reopened_at_ = now;
  try {
    socket_ = reopen_();
    ++stats_.reopens;
    spdlog::debug("[{}] socket opened anew", settings_.name);
  } catch (const std::system_error& e) {
    spdlog::debug("[{}] cannot open the socket anew: {}", settings_.name, e.what());
  }
}

}  // namespace meshcast::server
