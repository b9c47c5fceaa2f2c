#include "client/loss_model.hpp"

#include <algorithm>
#include <stdexcept>

namespace meshcast::client {

LossModel::LossModel(double loss, double good_to_bad, double bad_to_good, bool bursty, std::uint64_t seed)
    : loss_(loss), good_to_bad_(good_to_bad), bad_to_good_(bad_to_good), bursty_(bursty), rng_(seed) {
  // Start in the stationary distribution, so the first datagrams see the long-run loss.
  if (bursty_) bad_ = uniform_(rng_) < loss_;
}

LossModel LossModel::none() { return LossModel(0, 0, 1, false, 1); }

LossModel LossModel::independent(double p, std::uint64_t seed) {
  if (!(p >= 0 && p <= 1)) throw std::invalid_argument("loss must be a fraction 0..1");
  return LossModel(p, 0, 1, false, seed);
}

LossModel LossModel::bursts(double p, double mean_burst, std::uint64_t seed) {
  if (!(p >= 0 && p <= 1)) throw std::invalid_argument("loss must be a fraction 0..1");
  if (!(mean_burst >= 1)) throw std::invalid_argument("mean burst length must be at least 1");
  if (p == 0 || p == 1) return LossModel(p, p, 1 - p, true, seed);
  // Stationary loss = g/(g+b) with b = 1/L; g = pb/(1-p). g may not exceed 1, so for
  // p > L/(L+1) the good runs are single datagrams and the bursts grow to reach p.
  double b = 1.0 / mean_burst;
  double g = p * b / (1 - p);
  if (g > 1) {
    g = 1;
    b = (1 - p) / p;
  }
  return LossModel(p, g, b, true, seed);
}

double LossModel::mean_burst() const { return bursty_ ? 1.0 / bad_to_good_ : 1.0; }

bool LossModel::lose() {
  if (!bursty_) return loss_ > 0 && uniform_(rng_) < loss_;
  const bool lost = bad_;
  bad_ = bad_ ? uniform_(rng_) >= bad_to_good_ : uniform_(rng_) < good_to_bad_;
  return lost;
}

}  // namespace meshcast::client
