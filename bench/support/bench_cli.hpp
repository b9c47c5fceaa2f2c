// A benchmark's command line, as the tools have theirs: --help says what it measures, an
// argument it does not take is one line on stderr and exit 2 (not a run that misreads it), and
// an error during the run is one line and exit 1, never an abort.
#pragma once

#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "common/mesh_io.hpp"
#include "common/tool_main.hpp"

namespace meshcast::bench {

// A benchmark's input model; one that cannot be read is bad input (exit 2 under run_bench).
inline geometry::Mesh load_mesh(const std::string& path) {
  auto load = geometry::read_mesh(path);
  if (!load.ok()) throw std::invalid_argument(load.error);
  return std::move(load.mesh);
}

// Parses argv into `app`, then runs `work` (the benchmark's body) and returns the exit code.
// A std::invalid_argument from `work` is bad input (a missing model, say): exit 2.
template <typename Work>
int run_bench(CLI::App& app, int argc, char** argv, Work&& work) {
  return common::run_tool<std::invalid_argument>(app.get_name().c_str(), [&] {
    if (!common::parse_or_help<std::invalid_argument>(app, argc, argv)) return 0;
    return work();
  });
}

}  // namespace meshcast::bench
