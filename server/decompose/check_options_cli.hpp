// The command-line options of the server's check on its decomposition, shared by
// meshcast-prep, meshcast-sim and meshcast-server (checked_decomposition.hpp).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "common/cli_units.hpp"
#include "server/decompose/checked_decomposition.hpp"

namespace meshcast::server {

inline void add_check_options(CLI::App& app, CheckOptions& options) {
  app.add_option_function<double>(
         "--rebuild-tolerance", [&options](double percent) { options.tolerance = percent / 100; },
         "Hausdorff distance (% of the bounding-box diagonal) a lossless rebuild may reach: a simulated one "
         "is checked, and the input vertices around larger errors are kept in the base mesh (default " +
             CLI::detail::to_string(100 * options.tolerance) + ", 0: no check)")
      ->check(common::finite_range(0.0, 100.0))
      ->type_name("PCT");
  app.add_option("--check-rounds", options.max_rounds,
                 "decompositions the check may run after the first, 0..64 (default " +
                     std::to_string(options.max_rounds) + ")")
      ->check(common::unlabelled(CLI::Range(0, 64)))
      ->type_name("N");
}

}  // namespace meshcast::server
