// A channel: one model broadcast on one group. prepare_broadcast() does the slow part
// (model → Stream → Packetized → Carousel); Channel opens the socket and runs the sender.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <asio/io_context.hpp>

#include "proto/packetizer.hpp"
#include "server/carousel.hpp"
#include "server/decompose/checked_decomposition.hpp"
#include "server/sender.hpp"
#include "server/server_config.hpp"

namespace meshcast::server {

// Everything a channel sends, built once from its model.
struct Broadcast {
  std::shared_ptr<const Carousel> carousel;
  std::uint32_t n = 0;  // base + stream vertices
  std::string origin;   // "stream file" or "mesh prepared in 1.23 s"
};

// Loads the model (.mcs, or a mesh prepared in memory by the decomposer) and builds
// the carousel. Throws ConfigError with one line if the model is unusable, and
// DecomposeStopped if *stop turns true while a mesh is being prepared. A mesh's
// decomposition is checked by `check` (config.check says how), if one is given.
Broadcast prepare_broadcast(const ChannelConfig& config, const std::atomic<bool>* stop = nullptr,
                            const LosslessCheck& check = {});

// The start-up lines of §4: n, m, k, j, packets per cycle, base fragments, cycle and
// segment time, expected tune-in wait, redundancy (j−1)/k beside the measured extra bytes.
std::vector<std::string> describe(const ChannelConfig& config, const Broadcast& broadcast);

// --check's part for one channel: describe's first line, then j and the cycle time, which
// the broadcast's pace follows from.
std::string check_line(const ChannelConfig& config, const Broadcast& broadcast);

class Channel {
 public:
  // Opens the sender socket; throws std::system_error (one line) if that fails.
  // `on_finished` runs once the channel has sent config.cycles cycles (if that is set).
  Channel(asio::io_context& io, ChannelConfig config, Broadcast broadcast, std::function<void()> on_finished = {});
  ~Channel();
  Channel(const Channel&) = delete;
  Channel& operator=(const Channel&) = delete;

  void start() { sender_->start(); }
  void stop() { sender_->stop(); }
  bool finished() const { return sender_->finished(); }

  // True if `config` and `broadcast` would send exactly what this channel sends, the same way.
  bool same_as(const ChannelConfig& config, const Broadcast& broadcast) const;

  const ChannelConfig& config() const { return config_; }
  const Carousel& carousel() const { return *broadcast_.carousel; }
  const SenderStats& stats() const { return sender_->stats(); }

 private:
  ChannelConfig config_;
  Broadcast broadcast_;
  std::shared_ptr<Sender> sender_;
};

}  // namespace meshcast::server
