// The server checks its own decomposition: clients that hear every packet of one cycle are
// simulated, and where their rebuild strays from the input, the input vertices around the
// error are kept in the base mesh and the input is decomposed again.
//
// Why: the base mesh of a model with gaps or deep concave parts (bull's horns, femur's ends,
// cheese's holes) bridges them, and the stream's points, each inserted into its nearest
// triangle, refine the bridge instead of filling the gap: 15 of 65 libcgal-demo models ended a
// lossless rebuild more than 1% of the diagonal off (bull 4.2%, mannequin-devil 7.8%). A larger
// base mesh everywhere helps most models (4,000 faces: bull 0.61%) but not all (cheese 1.5%,
// b9_mesh 1.6%), and costs every model four times the base; keeping the vertices around the
// errors brings each of the 65 within 1% (bench/models, bench/results/models.txt).
#pragma once

#include <atomic>
#include <functional>

#include "common/lossless_verdict.hpp"
#include "server/decompose/decomposer.hpp"

namespace meshcast::server {

// Rebuilds `stream` as a client that hears it all would and measures it against `input`;
// `tolerance` (relative to the diagonal) is the error past which it names vertices to keep.
// Once *stop is true (if given) it may return early, with `stopped` set.
using LosslessCheck = std::function<geometry::LosslessVerdict(const proto::Stream& stream, const geometry::Mesh& input,
                                                              double tolerance, const std::atomic<bool>* stop)>;

struct CheckOptions {
  double tolerance = 0.005;  // Hausdorff of the lossless rebuild to reach, relative to the diagonal; 0: no check
  int max_rounds = 8;        // decompositions after the first
};

// Decomposes `input`, then again with more vertices kept, until the check's Hausdorff is at most
// the tolerance, it names nothing new, or the rounds are spent; returns the decomposition whose
// rebuild came closest (rounds can make it worse before better). Its summary tells the check's figures.
// Throws DecomposeStopped once *options.stop is true, as decompose does.
Decomposition decompose_checked(const geometry::Mesh& input, DecomposeOptions options, const LosslessCheck& check,
                                const CheckOptions& check_options);

}  // namespace meshcast::server
