// meshcast-sim: the broadcast offline. The same packetizer, carousel, session and rebuild
// engine as the daemons, with seeded loss instead of a network; prints one JSON object.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <random>
#include <span>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "client/client_options.hpp"
#include "client/early_option.hpp"
#include "client/lossless_check.hpp"
#include "client/loss_model.hpp"
#include "client/rebuilder.hpp"
#include "client/session.hpp"
#include "client/snapshot_writer.hpp"
#include "common/atomic_file.hpp"
#include "common/cli_units.hpp"
#include "common/logging.hpp"
#include "common/mesh_io.hpp"
#include "common/signing.hpp"
#include "common/stream_file_io.hpp"
#include "common/surface_distance.hpp"
#include "common/tool_main.hpp"
#include "proto/datagram.hpp"
#include "proto/packetizer.hpp"
#include "proto/stream_file.hpp"
#include "server/carousel.hpp"
#include "server/decompose/check_options_cli.hpp"

namespace {

using namespace meshcast;

struct Options {
  std::string input;
  double loss = 0;
  double burst = 0;
  std::uint64_t seed = 1;
  std::uint32_t j = 1;
  double tune_in = 0;
  std::uint32_t cycles = 1;
  std::size_t vertices = 0;
  bool lossless_base = false;
  std::string early = "with-base";
  std::string order = "stream";
  std::string out;
  std::string reference;
  std::size_t packet_size = proto::kDefaultPacketSize;
  std::string rate = "10M";
  std::size_t base_faces = 1000;
  server::CheckOptions check;  // for mesh input, as meshcast-prep
  int quant_bits = proto::kDefaultQuantBits;
  std::string log_level = "warn";
  std::string sign_key;    // sign the cycle as meshcast-server --sign-key does
  std::string verify_key;  // verify as meshcast-client --verify-key does
  std::string roi;         // refine as meshcast-client --roi does
  std::size_t max_vertices = client::Rebuilder::kDefaultMaxVertices;
};

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

proto::Stream load_stream(const Options& o) {
  if (common::is_stream_file(o.input)) {
    auto load = common::read_stream_file(o.input);
    if (!load.ok()) throw UsageError(o.input + ": " + load.error);
    return std::move(load.stream);
  }
  auto load = geometry::read_mesh(o.input);
  if (!load.ok()) throw UsageError(load.error);
  server::DecomposeOptions options;
  options.base_faces = o.base_faces;
  options.quant_bits = o.quant_bits;
  options.model_name = std::filesystem::path(o.input).stem().string();
  return server::decompose_checked(load.mesh, options, client::check_lossless, o.check).stream;
}

bool is_base_datagram(std::span<const std::uint8_t> datagram) {
  const auto frame = proto::unframe(datagram);
  return frame && frame.value().header.type != proto::PacketType::vertices;
}

int run(const Options& o) {
  std::optional<client::RegionOfInterest> roi;  // checked before a mesh is prepared
  try {
    if (!o.roi.empty()) roi = client::parse_roi(o.roi);
  } catch (const client::UsageError& e) {
    throw UsageError(e.what());
  }
  auto stream = load_stream(o);
  if (o.order == "random") {
    // A random permutation of all vertices, before the packetizer sees them.
    std::mt19937_64 rng(o.seed ^ 0x5eed0fde2ull);
    std::shuffle(stream.vertices.begin(), stream.vertices.end(), rng);
  }
  // The lossless rebuild cut to N vertices: a client that heard only the first N of the stream.
  if (o.vertices > 0 && o.vertices < stream.vertices.size()) stream.vertices.resize(o.vertices);
  const auto rate = common::parse_rate(o.rate);
  std::optional<common::SigningKey> sign_key;
  client::SessionOptions session_options;
  session_options.early = client::parse_early(o.early);
  try {
    if (!o.sign_key.empty()) sign_key = common::load_signing_key(o.sign_key);
    if (!o.verify_key.empty())
      session_options.verifier = std::make_shared<const common::Verifier>(common::load_public_key(o.verify_key));
  } catch (const common::KeyFileError& e) {
    throw UsageError(e.what());
  }
  const auto packets = proto::packetize(stream, o.packet_size - (sign_key ? proto::kSignatureSize : 0));
  server::Seal seal;
  if (sign_key) seal = [&sign_key](std::span<std::uint8_t> d) { sign_key->seal(d); };
  const server::Carousel carousel(packets, o.j, *rate, server::kIpv4UdpOverhead, seal);
  if (carousel.announce().j != o.j)  // as meshcast-server says it: j is at most the chunk count
    spdlog::warn("j = {} is more than the {} chunks; using j = {}", o.j, packets.chunks.size(),
                 carousel.announce().j);
  const auto& cycle = carousel.cycle();
  const std::size_t n = cycle.size();

  client::LossModel loss = o.burst > 0 ? client::LossModel::bursts(o.loss, o.burst, o.seed)
                                       : client::LossModel::independent(o.loss, o.seed);
  client::Session session(session_options);
  client::Rebuilder rebuilder(roi, o.max_vertices);
  const std::size_t start = std::min(n - 1, static_cast<std::size_t>(std::floor(o.tune_in * static_cast<double>(n))));
  const std::uint64_t offered = std::uint64_t{o.cycles} * n;
  std::uint64_t sent = 0, received = 0;
  std::optional<std::uint64_t> sent_to_base, sent_to_complete;
  while (sent < offered && session.state() != client::SessionState::complete) {
    const auto& datagram = cycle[(start + sent) % n];
    ++sent;
    // Every datagram draws from the loss model, so --lossless-base keeps the vertex losses.
    if (loss.lose() && !(o.lossless_base && is_base_datagram(datagram))) continue;
    ++received;
    auto event = session.push(datagram);
    const auto applied = rebuilder.apply(std::move(event), session.announce());
    if (applied.base_ready) sent_to_base = sent;
    if (applied.complete) sent_to_complete = sent;
  }
  // Listening ends: what came early and waits for its turn is inserted now.
  rebuilder.apply(session.release_held(), session.announce());

  const auto* engine = rebuilder.engine();
  const auto inserted = engine ? engine->stats().inserted : 0;
  const double seconds = rebuilder.insert_seconds();
  nlohmann::json j;
  j["packets_sent"] = sent;
  j["packets_received"] = received;
  j["vertices_received"] = session.vertices_received();
  j["vertices_inserted"] = inserted;
  j["insert_seconds"] = seconds;
  j["vertices_per_second"] = seconds > 0 ? static_cast<double>(inserted) / seconds : 0.0;
  j["model"] = stream.model_name;
  j["base_vertices"] = stream.base.positions.size();
  j["stream_vertices"] = stream.vertices.size();
  j["j"] = carousel.announce().j;
  j["packets_per_cycle"] = n;
  j["cycle_seconds"] = static_cast<double>(carousel.announce().cycle_us) * 1e-6;
  j["state"] = std::string(client::to_string(session.state()));
  j["cycles_to_base"] = sent_to_base ? nlohmann::json(static_cast<double>(*sent_to_base) / static_cast<double>(n))
                                     : nlohmann::json(nullptr);
  j["cycles_to_complete"] = sent_to_complete
                                ? nlohmann::json(static_cast<double>(*sent_to_complete) / static_cast<double>(n))
                                : nlohmann::json(nullptr);
  const auto& k = session.counters();
  j["packets_duplicate"] = k.packets_duplicate;
  j["packets_invalid"] = k.packets_invalid;
  j["packets_lost_estimate"] = k.packets_lost_estimate;
  j["packets_unsigned"] = k.packets_unsigned;
  j["packets_forged"] = k.packets_forged;
  // The same fields whether a base mesh came or not (then all 0), so that scripts need not ask.
  const client::EngineStats none{};
  const auto& s = engine ? engine->stats() : none;
  j["mesh_vertices"] = engine ? engine->mesh().n_vertices() : 0;
  j["mesh_faces"] = engine ? engine->mesh().n_faces() : 0;
  j["flips"] = s.flips;
  j["unfolded"] = s.unfolded;
  j["grid_coarsened"] = s.grid_coarsened;
  j["grid_refined"] = s.grid_refined;
  j["coincident"] = s.coincident;
  j["rejected"] = s.rejected;
  j["outside_box"] = s.outside_box;
  j["outside_roi"] = s.outside_roi;
  j["vertices_over_cap"] = rebuilder.over_cap();
  j["memory_bytes"] = engine ? engine->memory_bytes() : 0;
  j["session_bytes"] = session.memory_bytes();  // as meshcast-client's status has it

  if (!o.out.empty() && engine) {
    const auto format = geometry::mesh_format_of(o.out);
    std::string error;
    if (!client::write_mesh_atomically(engine->mesh(), o.out, *format, &error)) throw std::runtime_error(error);
  }
  if (!o.reference.empty()) {
    auto reference = geometry::read_mesh(o.reference);
    if (!reference.ok()) throw UsageError(reference.error);
    if (engine) {
      const auto d = geometry::surface_distance(engine->mesh(), reference.mesh);
      j["hausdorff"] = d.hausdorff;
      j["rms"] = d.rms;
    } else {
      j["hausdorff"] = nullptr;
      j["rms"] = nullptr;
    }
  }
  std::cout << j.dump() << std::endl;
  // The figures are out; the mesh asked for is not.
  if (!o.out.empty() && !engine) throw std::runtime_error("no base mesh was received; nothing to write to " + o.out);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"meshcast-sim: replays the broadcast offline (packetizer, carousel, session, rebuild engine) "
               "with seeded packet loss; prints one JSON object",
               "meshcast-sim"};
  app.get_formatter()->column_width(34);
  app.add_option("input", o.input, "stream file (.mcs) or mesh (.off .obj .ply .stl, prepared in memory)")
      ->required()
      ->type_name("STREAM.mcs|MESH");
  app.add_option("--loss", o.loss, "fraction of datagrams lost, 0..1 (default 0)")
      ->check(common::finite_range(0.0, 1.0))
      ->type_name("P");
  app.add_option("--burst", o.burst, "lose in Gilbert-Elliott bursts of this mean length (default: independent)")
      ->check(common::finite_range(1.0, 1e9))
      ->type_name("L");
  app.add_option("--seed", o.seed, "seed of the loss pattern and of --order random (default 1)")
      ->check(common::not_negative())
      ->type_name("S");
  app.add_option("--j", o.j, "base-mesh repetitions per cycle (default 1)")
      ->check(common::unlabelled(CLI::Range(1u, 1u << 20)))
      ->type_name("J");
  app.add_option("--tune-in", o.tune_in, "start listening at this fraction of the cycle, 0..1 (default 0)")
      ->check(common::finite_range(0.0, 1.0))
      ->type_name("FRACTION");
  app.add_option("--cycles", o.cycles, "listen for at most this many cycles (default 1)")
      ->check(common::unlabelled(CLI::Range(1u, 1u << 20)))
      ->type_name("N");
  app.add_option("--vertices", o.vertices,
                 "broadcast only the first N stream vertices (a cut of the stream; 0: all, the default)")
      ->check(common::unlabelled(CLI::Range(std::size_t{0}, std::size_t{proto::kMaxStreamVertices})))
      ->type_name("N");
  app.add_flag("--lossless-base", o.lossless_base,
               "spare ANNOUNCE and BASE datagrams from the loss: isolates the effect of lost vertices");
  client::add_early_option(app, o.early);
  app.add_option("--order", o.order, "vertex order: stream, or random (a seeded permutation)")
      ->check(common::unlabelled(CLI::IsMember({"stream", "random"})))
      ->type_name("stream|random");
  app.add_option("--out", o.out, "write the rebuilt mesh here (.ply .obj .off .stl)")
      ->check(CLI::Validator(geometry::unwritable_mesh_file, ""))  // before the run: it can take minutes
      ->type_name("FILE");
  app.add_option("--reference", o.reference,
                 "report Hausdorff and RMS distance to this mesh (relative to its diagonal)")
      ->type_name("MESH");
  app.add_option("--packet-size", o.packet_size, "largest datagram, 512..65000 bytes (default 1200)")
      ->check(common::unlabelled(CLI::Range(proto::kMinPacketSize, proto::kMaxPacketSize)))
      ->type_name("BYTES");
  app.add_option("--rate", o.rate, "bit rate for the reported cycle time (default 10M)")
      ->check(common::rate_validator())
      ->type_name("RATE");
  app.add_option("--base-faces", o.base_faces, "base-mesh size for mesh input (default 1000)")
      ->check(common::unlabelled(CLI::Range(server::kFewestBaseFaces, std::size_t{1} << 21)))
      ->type_name("N");
  server::add_check_options(app, o.check);
  app.add_option("--quant-bits", o.quant_bits, "quantization for mesh input, 8..24 (default 16)")
      ->check(common::unlabelled(CLI::Range(proto::kMinQuantBits, proto::kMaxQuantBits)))
      ->type_name("B");
  app.add_option("--log-level", o.log_level, "trace|debug|info|warn|error|off (default warn)")
      ->check(common::log_level_validator())
      ->type_name("LEVEL");
  app.add_option("--sign-key", o.sign_key, "sign every datagram with this Ed25519 secret key (as meshcast-server)")
      ->type_name("FILE");
  app.add_option("--verify-key", o.verify_key, "accept only datagrams signed with this public key (as meshcast-client)")
      ->type_name("FILE");
  app.add_option("--roi", o.roi, "refine only inside sphere:X,Y,Z,R or box:X0,Y0,Z0,X1,Y1,Z1 (as meshcast-client)")
      ->type_name("REGION");
  app.add_option("--max-vertices", o.max_vertices,
                 "the largest mesh rebuilt, in vertices (as meshcast-client; default 8388608); the rest are counted "
                 "(vertices_over_cap)")
      ->check(
          common::unlabelled(CLI::Range(client::Rebuilder::kFewestMaxVertices, client::Rebuilder::kMostMaxVertices)))
      ->type_name("N");
  common::add_config_option(app);
  return common::run_tool<UsageError, std::invalid_argument>("meshcast-sim", [&] {
    if (!common::parse_or_help<UsageError>(app, argc, argv)) return 0;
    // As meshcast-prep's --output: a rebuild written over the mesh it came from, or over the
    // reference it is measured against, once replaced that file with a lossy copy, exit 0.
    for (const auto& [what, path] : {std::pair{"input", o.input}, std::pair{"--reference", o.reference}})
      if (!o.out.empty() && !path.empty() && common::same_file(path, o.out))
        throw UsageError("--out " + o.out + " is the " + what + " " + path + ": it would be overwritten");
    common::setup_logging(o.log_level, "meshcast-sim");
    return run(o);
  });
}
