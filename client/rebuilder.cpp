#include "client/rebuilder.hpp"

#include <algorithm>

#include "common/base_mesh.hpp"

namespace meshcast::client {

Rebuilder::Rebuilder(std::optional<RegionOfInterest> roi, std::size_t max_vertices)
    : roi_(roi), max_vertices_(max_vertices) {}

void Rebuilder::reset() {
  engine_.reset();
  quantizer_.reset();
  model_name_.clear();
  vertices_applied_ = 0;
  complete_ = false;
  insert_time_ = {};
  rejected_base_faces_ = 0;
  over_cap_ = 0;
}

Applied Rebuilder::apply(Event&& event, const proto::Announce* announce,
                         const std::function<void(const geometry::Mesh& base)>& on_base) {
  Applied applied;
  if (event.session_changed) {
    if (engine_) applied.old_vertices = insert(event.old_vertices);
    reset();
  }
  if (event.base && announce) {
    reset();
    quantizer_.emplace(announce->box, announce->quant_bits);
    model_name_ = announce->model_name;
    auto base = geometry::to_mesh(*event.base, *quantizer_, &rejected_base_faces_);
    if (on_base) on_base(base);
    // The engine sizes its arrays, grid and vertex cap from this; past the cap it rejects.
    const std::size_t expected =
        std::min(max_vertices_, std::size_t{announce->base_vertices} + announce->stream_vertices);
    engine_ = std::make_unique<RebuildEngine>(std::move(base), announce->box, announce->flip, expected, roi_);
    applied.base_ready = true;
  }
  if (engine_) {
    applied.vertices = insert(event.vertices);
    vertices_applied_ += applied.vertices;
    if (event.complete) complete_ = applied.complete = true;
  }
  return applied;
}

std::size_t Rebuilder::insert(const std::vector<proto::VertexPacket>& packets) {
  std::size_t inserted = 0;
  for (const auto& packet : packets) {
    points_.clear();
    for (const auto& v : packet.vertices) {
      const auto p = quantizer_->dequantize(v.position);
      points_.push_back({geometry::Point(p[0], p[1], p[2]), v.feature});
    }
    const std::size_t room = max_vertices_ - std::min(max_vertices_, engine_->mesh().n_vertices());
    if (points_.size() > room) {
      over_cap_ += points_.size() - room;
      points_.resize(room);
    }
    if (points_.empty()) continue;
    const auto start = std::chrono::steady_clock::now();
    engine_->insert_batch(points_);
    insert_time_ += std::chrono::steady_clock::now() - start;
    inserted += points_.size();
  }
  return inserted;
}

}  // namespace meshcast::client
