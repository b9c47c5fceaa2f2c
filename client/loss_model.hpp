// Seeded packet loss for meshcast-sim: independent (Bernoulli) or in bursts by the
// two-state Gilbert–Elliott chain (good: nothing lost, bad: everything lost).
#pragma once

#include <cstdint>
#include <random>

namespace meshcast::client {

// Decides, datagram by datagram, which ones the network loses.
// Bursts: mean burst length L (at least; longer where P > L/(L+1) needs it), long-run loss P.
class LossModel {
 public:
  static LossModel none();
  static LossModel independent(double p, std::uint64_t seed);
  static LossModel bursts(double p, double mean_burst, std::uint64_t seed);

  bool lose();  // the next datagram's fate
  double loss() const { return loss_; }
  double mean_burst() const;

 private:
  LossModel(double loss, double good_to_bad, double bad_to_good, bool bursty, std::uint64_t seed);

  double loss_;
  double good_to_bad_;
  double bad_to_good_;
  bool bursty_;
  bool bad_ = false;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

}  // namespace meshcast::client
