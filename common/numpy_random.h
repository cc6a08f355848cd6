// numpy_random.h — numpy's legacy RandomState (MT19937, random_sample, uniform, legacy Gaussian), bit-exact.
// dm_control draws every initial state from RandomState(seed); this reproduces those draws. It must never
// change its algorithm: the determinism and dm_control-parity tests pin its outputs to numpy 1.24's.
#pragma once

#include <array>
#include <cstdint>

namespace rcac {

class NumpyRandomState {
 public:
  static constexpr int kStateSize = 624;

  // Same as numpy.random.RandomState(seed) for an integer seed in [0, 2^32).
  explicit NumpyRandomState(uint32_t seed = 0) { reseed(seed); }
  void reseed(uint32_t seed);

  uint32_t next_uint32();                    // one raw MT19937 output
  double random_sample();                    // [0, 1) with 53 random bits
  double uniform(double low, double high);   // low + (high - low) * random_sample()
  double randn();                            // standard normal, legacy polar method with its cache

  // The full state, for checkpoints: equal states give equal futures.
  struct State {
    std::array<uint32_t, kStateSize> key{};
    int pos = kStateSize;
    bool has_gauss = false;
    char pad_[3] = {};  // explicit and zero: checkpoints store this struct's bytes (no indeterminate padding)
    double gauss = 0.0;
    bool operator==(const State&) const = default;
  };
  static_assert(sizeof(State) == 4 * kStateSize + 4 + 1 + 3 + 8, "State must have no implicit padding");
  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

 private:
  void regenerate();
  State s_;
};

}  // namespace rcac
