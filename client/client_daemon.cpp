#include "client/client_daemon.hpp"

#include <sys/socket.h>

#include <csignal>
#include <cstring>
#include <functional>
#include <memory>
#include <thread>

#include <asio/io_context.hpp>
#include <asio/signal_set.hpp>
#include <spdlog/spdlog.h>

#include "client/intake.hpp"
#include "client/rebuild_thread.hpp"
#include "client/receiver.hpp"
#include "common/sd_notify.hpp"
#include "common/version.hpp"

namespace meshcast::client {
namespace {

// A receive buffer as large as asked: SO_RCVBUF is capped by net.core.rmem_max, which
// SO_RCVBUFFORCE may exceed when the process has CAP_NET_ADMIN.
// False if the kernel would not grant it.
bool force_receive_buffer(asio::ip::udp::socket& socket, int bytes) {
  if (bytes <= 0) return true;
  asio::socket_base::receive_buffer_size granted;
  std::error_code ec;
  socket.get_option(granted, ec);
  if (!ec && granted.value() >= bytes) return true;  // Linux reports twice what was set
  if (::setsockopt(socket.native_handle(), SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof bytes) == 0) return true;
  spdlog::warn("receive buffer is {} bytes, not {} (raise net.core.rmem_max)", ec ? 0 : granted.value(), bytes);
  return false;
}

}  // namespace

int run_client(const ClientOptions& options) {
  asio::io_context io;
  // Signals first: a SIGTERM that arrives while joining must not kill the process unsaved.
  // SIGHUP (a closed terminal, or a reload, which the client does not have) stops as SIGTERM
  // does, with the final snapshot, instead of killing the process unsaved.
  asio::signal_set signals(io, SIGTERM, SIGINT, SIGHUP);
  signals.add(SIGUSR1);
  // Nor does a stray SIGUSR2 kill it, nor a write to a closed pipe (stderr's reader gone).
  signals.add(SIGUSR2);
  std::signal(SIGPIPE, SIG_IGN);
  Signals flags;
  std::function<void()> do_signal;
  do_signal = [&] {
    signals.async_wait([&](const std::error_code& error, int number) {
      if (error) return;
      if (number == SIGUSR1) {
        flags.snapshot = true;
      } else if (number == SIGUSR2) {
        spdlog::info("signal {} ({}): ignored, SIGUSR1 asks for a snapshot", number, strsignal(number));
      } else {
        // Only "stopping": the rebuild thread, which knows whether there is a model to write,
        // says at exit what it wrote (snapshot (exit): ...).
        spdlog::info("signal {} ({}): stopping", number, strsignal(number));
        flags.stop = true;
      }
      do_signal();
    });
  };
  do_signal();

  common::ReceiverOptions receiver_options;
  receiver_options.interface = options.interface;
  receiver_options.rcvbuf = options.rcvbuf;
  receiver_options.source = options.source;
  // Tune-in is the join: the kernel queues datagrams from then on, so every seconds_to_*
  // counts from here, not from when the threads are ready to read them.
  const auto start = RebuildThread::Clock::now();
  auto socket = common::open_receiver(io, options.group, receiver_options);
  // A buffer the kernel refused is said once, not again at every rejoin (the socket then has
  // what SO_RCVBUF could get, as the first one has).
  bool buffer_granted = force_receive_buffer(socket, options.rcvbuf);
  WorkQueue queue(options.queue, options.queue_bytes);
  SessionOptions session_options;
  session_options.buffer_bytes = options.buffer_bytes;
  session_options.early = options.early;
  if (options.verify_key) {
    session_options.verifier = std::make_shared<const common::Verifier>(*options.verify_key);
    spdlog::info("verifying signatures with Ed25519 key {} (fingerprint {}); unsigned and forged datagrams are dropped",
                 options.verify_key_path, common::fingerprint(*options.verify_key));
  }
  Intake intake(session_options, queue);
  auto reopen = [&] {
    auto fresh = common::open_receiver(io, options.group, receiver_options);
    if (buffer_granted) buffer_granted = force_receive_buffer(fresh, options.rcvbuf);
    return fresh;
  };
  Receiver receiver(
      std::move(socket), [&intake](std::span<const std::uint8_t> d) { intake.on_datagram(d); }, reopen);
  receiver.start();
  spdlog::info("{}: joined {}; receive buffer {} bytes", common::version_line("meshcast-client"), join_text(options),
               receiver.receive_buffer());
  common::notify_ready();

  RebuildThread worker(options, queue, intake, receiver, flags);
  int exit_code = kExitOk;
  std::thread rebuild([&] {
    try {
      switch (worker.run(start)) {
        case Finish::timed_out: exit_code = kExitTimeout; break;
        case Finish::unsaved: exit_code = kExitUnsaved; break;
        default: exit_code = kExitOk; break;
      }
    } catch (const std::exception& e) {
      spdlog::critical("rebuild thread: {}", e.what());
      exit_code = 1;
    }
    io.stop();
  });
  io.run();
  flags.stop = true;  // io stopped for another reason: let the worker finish too
  rebuild.join();
  receiver.stop();
  return exit_code;
}

}  // namespace meshcast::client
