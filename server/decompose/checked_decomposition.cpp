#include "server/decompose/checked_decomposition.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

namespace meshcast::server {

namespace {

// Adds the points `keep` lacks; returns how many.
std::size_t merge(std::vector<proto::QuantizedPoint>& keep, std::vector<proto::QuantizedPoint> more) {
  const std::size_t before = keep.size();
  keep.insert(keep.end(), more.begin(), more.end());
  std::sort(keep.begin(), keep.end());
  keep.erase(std::unique(keep.begin(), keep.end()), keep.end());
  return keep.size() - before;
}

}  // namespace

Decomposition decompose_checked(const geometry::Mesh& input, DecomposeOptions options, const LosslessCheck& check,
                                const CheckOptions& check_options) {
  if (!(check_options.tolerance > 0)) return decompose(input, options);
  const auto start = std::chrono::steady_clock::now();
  Decomposition best;
  for (int round = 0;; ++round) {
    Decomposition d = decompose(input, options);
    const auto check_start = std::chrono::steady_clock::now();
    auto verdict = check(d.stream, input, check_options.tolerance, options.stop);
    const double check_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - check_start).count();
    if (verdict.stopped || (options.stop && options.stop->load())) throw DecomposeStopped();
    const auto& dist = verdict.distance;
    spdlog::info(
        "lossless rebuild of decomposition {}: Hausdorff {:.3f}%, RMS {:.4f}% of the diagonal; "
        "{} vertices kept in the base mesh; decomposed in {:.2f} s, checked in {:.2f} s",
        round + 1, 100 * dist.hausdorff, 100 * dist.rms, d.summary.kept_vertices, d.summary.seconds, check_seconds);
    d.summary.lossless_hausdorff = dist.hausdorff;
    d.summary.lossless_rms = dist.rms;
    const bool better = !best.summary.lossless_hausdorff || dist.hausdorff < *best.summary.lossless_hausdorff;
    if (better) best = std::move(d);
    best.summary.decompositions = round + 1;
    if (dist.hausdorff <= check_options.tolerance || round == check_options.max_rounds) break;
    if (merge(options.keep, std::move(verdict.keep)) == 0) break;
  }
  best.summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& s = best.summary;
  if (*s.lossless_hausdorff > check_options.tolerance)
    spdlog::warn(
        "lossless rebuild reaches Hausdorff {:.3f}% after {} decompositions (tolerance {:.3f}%); "
        "a larger --base-faces may help",
        100 * *s.lossless_hausdorff, s.decompositions, 100 * check_options.tolerance);
  return best;
}

}  // namespace meshcast::server
