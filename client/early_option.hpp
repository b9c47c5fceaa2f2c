// --early, shared by meshcast-client and meshcast-sim: when the vertex packets that come
// before the base mesh are inserted (client/session.hpp, EarlyPackets).
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "client/session.hpp"
#include "common/cli_units.hpp"

namespace meshcast::client {

inline void add_early_option(CLI::App& app, std::string& value) {
  app.add_option("--early", value,
                 "when vertices that arrive before the base mesh are inserted: with-base (all at once, as soon as it "
                 "is complete; default) or in-turn (when the broadcast comes round to where they were sent: the "
                 "carousel's own order, as for a client that tuned in at a base mesh)")
      ->check(common::unlabelled(CLI::IsMember({"with-base", "in-turn"})))
      ->type_name("with-base|in-turn");
}

inline EarlyPackets parse_early(const std::string& value) {
  return value == "in-turn" ? EarlyPackets::in_turn : EarlyPackets::with_base;
}

}  // namespace meshcast::client
