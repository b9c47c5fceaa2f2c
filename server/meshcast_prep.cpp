// meshcast-prep: turns a mesh file into a .mcs stream (base mesh + ordered vertex stream, §3.4),
// or with --inspect prints a stream file's header and counts.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "client/lossless_check.hpp"
#include "common/atomic_file.hpp"
#include "common/cli_units.hpp"
#include "common/logging.hpp"
#include "common/mesh_io.hpp"
#include "common/stream_file_io.hpp"
#include "common/tool_main.hpp"
#include "proto/result.hpp"
#include "proto/stream_file.hpp"
#include "server/decompose/check_options_cli.hpp"
#include "server/server_config.hpp"

namespace {

using namespace meshcast;

constexpr const char* kTool = "meshcast-prep";

// --base-faces as meshcast-server takes it (server_config.cpp), in its words: a mesh either
// one prepares takes the same values.
CLI::Validator base_faces_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        if (server::parse_base_faces(text)) return "";
        return "must be a whole number >= " + std::to_string(server::kFewestBaseFaces) + ": " + text;
      },
      "");
}

int inspect(const std::string& path) {
  const auto load = common::read_stream_file(path);
  if (!load.ok()) throw std::invalid_argument(path + ": " + load.error);
  const proto::Stream& s = load.stream;
  std::size_t feature_vertices = 0, feature_stream = 0;
  for (bool f : s.base.feature_vertex) feature_vertices += f;
  for (const auto& v : s.vertices) feature_stream += v.feature;
  const std::size_t chunks = s.chunk_size > 0 ? (s.vertices.size() + s.chunk_size - 1) / s.chunk_size : 0;
  std::printf("file          %s (%zu bytes, format version %u)\n", path.c_str(), load.file_bytes,
              proto::kStreamFileVersion);
  std::printf("model         %s\n", s.model_name.empty() ? "(unnamed)" : s.model_name.c_str());
  std::printf("box           [%g %g %g] - [%g %g %g]\n", s.box.min[0], s.box.min[1], s.box.min[2], s.box.max[0],
              s.box.max[1], s.box.max[2]);
  std::printf("quantization  %u bits per axis\n", s.quant_bits);
  std::printf(
      "flip          area ratio %g, crease %g deg, normal variation %g deg, min-angle max crease %g deg, budget %u\n",
      s.flip.area_ratio, s.flip.crease_deg, s.flip.normal_variation_deg, s.flip.min_angle_max_crease_deg,
      s.flip.flip_budget);
  std::printf("base mesh     %zu vertices (%zu feature), %zu faces, %zu feature edges\n", s.base.positions.size(),
              feature_vertices, s.base.faces.size(), s.base.feature_edges.size());
  std::printf("stream        %zu vertices (%zu feature)\n", s.vertices.size(), feature_stream);
  std::printf("chunks        %zu of m = %u vertices\n", chunks, s.chunk_size);
  std::printf("total         %zu vertices\n", s.base.positions.size() + s.vertices.size());
  return 0;
}

int prep(int argc, char** argv) {
  CLI::App app{"meshcast-prep: decomposes a mesh into a base mesh and an ordered vertex stream (.mcs) for "
               "meshcast-server",
               kTool};
  app.get_formatter()->column_width(28);
  std::string mesh_path, out_path, inspect_path, log_level = "info";
  server::DecomposeOptions options;
  app.add_option("MESH", mesh_path, "input mesh (.off .obj .ply .stl)")->type_name("");
  app.add_option("-o,--output", out_path, "output stream file (.mcs)")
      ->check(CLI::Validator(common::unwritable_file, ""))  // before the decomposition, which can take a minute
      ->type_name("FILE");
  app.add_option("--base-faces", options.base_faces,
                 "face count the base mesh is decimated to, at least " + std::to_string(server::kFewestBaseFaces) +
                     " (default " + std::to_string(options.base_faces) + ")")
      ->check(base_faces_validator())
      ->type_name("N");
  app.add_option("--feature-angle", options.feature_angle_deg,
                 "dihedral angle above which an edge is a feature edge, 0..180 (default " +
                     CLI::detail::to_string(options.feature_angle_deg) + ")")
      ->check(common::finite_range(0.0, 180.0))
      ->type_name("DEG");
  app.add_option("--quant-bits", options.quant_bits,
                 "bits per axis of the quantized positions, 8..24 (default " + std::to_string(options.quant_bits) + ")")
      ->check(common::unlabelled(CLI::Range(proto::kMinQuantBits, proto::kMaxQuantBits)))
      ->type_name("B");
  app.add_option("--chunk-size", options.chunk_size, "vertices per chunk m (default 0: the base vertex count)")
      ->check(common::unlabelled(CLI::Range(std::size_t{0}, std::size_t{proto::kMaxStreamVertices})))
      ->type_name("M");
  server::CheckOptions check;
  server::add_check_options(app, check);
  app.add_option("--log-level", log_level, "trace|debug|info|warn|error|off (default info)")
      ->check(common::log_level_validator())
      ->type_name("LEVEL");
  app.add_option("--inspect", inspect_path, "print the header and counts of a stream file and exit")
      ->type_name("STREAM.mcs");
  common::add_config_option(app);

  if (!common::parse_or_help<std::invalid_argument>(app, argc, argv)) return 0;
  common::setup_logging(log_level, kTool);

  if (!inspect_path.empty()) {
    if (!mesh_path.empty() || !out_path.empty()) throw std::invalid_argument("--inspect takes no MESH or --output");
    return inspect(inspect_path);
  }
  if (mesh_path.empty()) throw std::invalid_argument("missing MESH (see --help)");
  if (out_path.empty()) throw std::invalid_argument("missing -o OUT.mcs (see --help)");
  if (common::same_file(mesh_path, out_path))
    throw std::invalid_argument("--output " + out_path + " is the input " + mesh_path + ": it would be overwritten");
  // meshcast-server and meshcast-sim tell a stream file from a mesh by its extension alone.
  if (geometry::mesh_format_of(out_path))
    throw std::invalid_argument("--output: " + out_path + " names a mesh format; stream files end in .mcs");

  auto loaded = geometry::read_mesh(mesh_path);
  if (!loaded.ok()) throw std::invalid_argument(loaded.error);
  if (loaded.dropped_isolated > 0) spdlog::warn("dropped {} isolated vertices", loaded.dropped_isolated);
  if (loaded.dropped_degenerate > 0) spdlog::warn("dropped {} zero-area faces", loaded.dropped_degenerate);
  spdlog::info("{}: {} vertices, {} faces", mesh_path, loaded.mesh.n_vertices(), loaded.mesh.n_faces());

  options.model_name = std::filesystem::path(mesh_path).stem().string();
  server::Decomposition decomposition;
  try {
    decomposition = server::decompose_checked(loaded.mesh, options, client::check_lossless, check);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(mesh_path + ": " + e.what());
  }
  std::string error;
  // A path that cannot be written is the user's to fix, like a bad option (exit 2).
  const auto bytes = proto::encode_stream_file(decomposition.stream);
  if (const auto n = common::remove_stale_temporaries(out_path))
    spdlog::info("removed {} stale temporary file(s) beside {} (left by a run that was killed)", n, out_path);
  if (!common::write_file_atomically(out_path, {reinterpret_cast<const char*>(bytes.data()), bytes.size()}, &error))
    throw std::invalid_argument(error);

  const auto& s = decomposition.summary;
  const nlohmann::json summary = {
      {"input_vertices", s.input_vertices},
      {"input_faces", s.input_faces},
      {"base_vertices", s.base_vertices},
      {"base_faces", s.base_faces},
      {"stream_vertices", s.stream_vertices},
      {"feature_edges", s.feature_edges},
      {"locked_vertices", s.locked_vertices},
      {"kept_vertices", s.kept_vertices},
      {"decompositions", s.decompositions},
      {"lossless_hausdorff", s.lossless_hausdorff ? nlohmann::json(*s.lossless_hausdorff) : nlohmann::json()},
      {"lossless_rms", s.lossless_rms ? nlohmann::json(*s.lossless_rms) : nlohmann::json()},
      {"chunk_size", decomposition.stream.chunk_size},
      {"stopped_early", s.stopped_early},
      {"dropped_isolated", loaded.dropped_isolated},
      {"dropped_degenerate", loaded.dropped_degenerate},
      {"seconds", s.seconds},
  };
  std::cout << summary.dump() << std::endl;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return common::run_tool<std::invalid_argument>(kTool, [&] { return prep(argc, argv); });
}
