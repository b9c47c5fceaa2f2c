// A benchmark's command line, as the tools have theirs: --help says what it measures, an
// argument it does not take is one line on stderr and exit 2 (not a run that misreads it), and
// an error during the run is one line and exit 1, never an abort.
#pragma once

#include <stdexcept>

#include <CLI/CLI.hpp>

#include "common/tool_main.hpp"

namespace meshcast::bench {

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
