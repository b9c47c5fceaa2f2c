// The command-line options of the server's check on its decomposition, shared by
// meshcast-prep, meshcast-sim and meshcast-server (checked_decomposition.hpp).
#pragma once

#include <CLI/CLI.hpp>

#include "common/cli_units.hpp"
#include "server/decompose/checked_decomposition.hpp"

namespace meshcast::server {

inline void add_check_options(CLI::App& app, CheckOptions& options) {
  app.add_option_function<double>(
         "--rebuild-tolerance", [&options](double percent) { options.tolerance = percent / 100; },
         "Hausdorff distance (% of the bounding-box diagonal) a lossless rebuild may reach: a simulated one "
         "is checked, and the input vertices around larger errors are kept in the base mesh (0: no check)")
      ->default_str("0.5")
      ->check(common::finite_range(0.0, 100.0));
  app.add_option("--check-rounds", options.max_rounds, "Decompositions the check may run after the first")
      ->capture_default_str()
      ->check(CLI::Range(0, 64));
}

}  // namespace meshcast::server
