// Feeds the session's events to a rebuild engine: builds it from the base mesh,
// dequantizes and inserts vertex packets. Shared by meshcast-client and meshcast-sim.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/rebuild_engine.hpp"
#include "client/region_of_interest.hpp"
#include "client/session.hpp"
#include "proto/announce.hpp"
#include "proto/quantizer.hpp"

namespace meshcast::client {

// What one event changed.
struct Applied {
  bool base_ready = false;
  bool complete = false;
  std::size_t vertices = 0;  // stream vertices handed to the engine
  std::size_t old_vertices = 0;  // on a session change: put into the old model before it was dropped
};

// Owns the engine of the current session. An event whose session_changed is set puts its
// old_vertices into the old model, then starts over: a shell that writes the old model's
// final snapshot applies them first (slice_event), then snapshots, then applies the rest.
class Rebuilder {
 public:
  // The largest mesh, in vertices (base and inserted), whatever an ANNOUNCE claims: a forged
  // count must not size the engine, and a model larger than the client can hold is rebuilt
  // from its first vertices. Vertices past it are dropped (over_cap). 8.4M vertices at about
  // 280 bytes each keep the engine near 2.3 GB.
  static constexpr std::size_t kDefaultMaxVertices = std::size_t{1} << 23;
  // The values --max-vertices takes (meshcast-client, meshcast-sim): from a tetrahedron's 4 to
  // 2^29 (about 150 GB).
  static constexpr std::size_t kFewestMaxVertices = 4, kMostMaxVertices = std::size_t{1} << 29;

  explicit Rebuilder(std::optional<RegionOfInterest> roi = std::nullopt,
                     std::size_t max_vertices = kDefaultMaxVertices);

  // `announce` is the session's (Session::announce()) when the event carries a base or vertices.
  // `on_base` gets the bare base mesh as soon as it is decoded: before the engine is set up
  // (2 ms for 1.66M expected vertices; 0.12 s when the voxel grid was sized for them), so a
  // first snapshot need not wait for that, and before any vertex goes in.
  Applied apply(Event&& event, const proto::Announce* announce,
                const std::function<void(const geometry::Mesh& base)>& on_base = {});

  bool has_mesh() const { return engine_ != nullptr; }
  const geometry::Mesh& mesh() const { return engine_->mesh(); }
  const RebuildEngine* engine() const { return engine_.get(); }
  const std::string& model_name() const { return model_name_; }
  std::uint64_t vertices_applied() const { return vertices_applied_; }  // of this session
  bool complete() const { return complete_; }
  // Time spent in the engine's insert_batch (this session), the figure meshcast-sim reports.
  double insert_seconds() const { return std::chrono::duration<double>(insert_time_).count(); }
  std::size_t rejected_base_faces() const { return rejected_base_faces_; }
  std::size_t max_vertices() const { return max_vertices_; }
  // Stream vertices of this session dropped because the mesh had max_vertices.
  std::uint64_t over_cap() const { return over_cap_; }

 private:
  void reset();
  std::size_t insert(const std::vector<proto::VertexPacket>& packets);  // stream vertices inserted

  std::optional<RegionOfInterest> roi_;
  std::size_t max_vertices_;
  std::unique_ptr<RebuildEngine> engine_;
  std::optional<proto::Quantizer> quantizer_;
  std::string model_name_;
  std::uint64_t vertices_applied_ = 0;
  bool complete_ = false;
  std::chrono::steady_clock::duration insert_time_{};
  std::size_t rejected_base_faces_ = 0;
  std::uint64_t over_cap_ = 0;
  std::vector<StreamPoint> points_;  // reused per packet
};

}  // namespace meshcast::client
