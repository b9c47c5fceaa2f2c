// The client's half of the server's check on its decomposition (server/decompose/
// checked_decomposition.hpp): lossless cycles rebuilt as meshcast-client would, no network.
#pragma once

#include <atomic>

#include "common/lossless_verdict.hpp"
#include "common/mesh.hpp"
#include "proto/types.hpp"

namespace meshcast::client {

// Rebuilds `stream` twice as a client that hears every packet of one cycle would (the packets
// proto::packetize cuts at the default packet size, each inserted as one batch): in stream order,
// and in a seeded random permutation, which stands for the clients that tune in mid-cycle with
// j > 1 or lose packets and so insert out of order. Bull, femur, mannequin-devil and cheese,
// checked in stream order only, rebuilt within 0.65% in that order but up to 5.4% in random
// order or tuned in mid-cycle with j = 4; checked in both, within 0.97% in every one of these.
// Measures each rebuild against `input` (the verdict has the worse) and names for the base mesh
// the corners of the input's faces with a distance sample farther than `tolerance` (relative to
// the input's diagonal) from the rebuild, and of the rebuilt faces with one that far from the
// input, with the corners of the input face nearest to it: both the bridge over a gap and the
// gap's floor. The two orders run at once, on two threads, each with its own engine and
// rebuilt mesh (twice the memory of one rebuild). Once *stop is true it returns, with
// `stopped` set, after the packets being inserted; a distance measurement under way is not
// interrupted (about half a minute for 1.66M vertices).
geometry::LosslessVerdict check_lossless(const proto::Stream& stream, const geometry::Mesh& input, double tolerance,
                                         const std::atomic<bool>* stop = nullptr);

}  // namespace meshcast::client
