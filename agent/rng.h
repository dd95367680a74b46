// A small, fast, seedable random number generator with portable draws, so
// that a simulation is a pure function of its seed on every platform
// (std::uniform_int_distribution is implementation-defined).
#pragma once

#include <sys/random.h>

#include <cmath>
#include <cstdint>

namespace flotilla {

// 32 bits of the kernel's entropy (getrandom), for what must not repeat
// across processes (run ids, access tokens); never for a simulation, which
// draws from its seed. Not std::random_device: libstdc++'s takes the CPU's
// RDRAND where there is one, and on this kind of virtual machine that
// repeated values (7 collisions in 4,096 draws of 32 bits, where 0.002 are
// expected).
inline uint32_t SystemRandom32() {
  uint32_t v = 0;
  while (getrandom(&v, sizeof v, 0) != static_cast<ssize_t>(sizeof v)) {
  }
  return v;
}

// SplitMix64: turns (seed, stream) into well-spread generator state.
inline uint64_t SplitMix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// xoshiro256** (Blackman & Vigna). A value type: copy it to fork a stream.
class Rng {
 public:
  // Independent streams for (seed, stream), e.g. one per run.
  explicit Rng(uint64_t seed, uint64_t stream = 0) {
    uint64_t x = seed ^ (stream * 0xD1B54A32D192ED03ull);
    for (uint64_t& w : s_) w = SplitMix64(x);
  }

  uint64_t Next() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, n), n >= 1 (Lemire's nearly divisionless method).
  uint32_t Below(uint32_t n) {
    uint64_t m = (Next() >> 32) * n;
    uint32_t low = static_cast<uint32_t>(m);
    if (low < n) {
      const uint32_t threshold = static_cast<uint32_t>(-n) % n;
      while (low < threshold) {
        m = (Next() >> 32) * n;
        low = static_cast<uint32_t>(m);
      }
    }
    return static_cast<uint32_t>(m >> 32);
  }

  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

  bool Bernoulli(double p) { return p >= 1.0 || (p > 0.0 && Uniform() < p); }

  // A standard normal draw (Box-Muller, one of the pair: two uniforms).
  double Gaussian() {
    const double u = 1.0 - Uniform();  // in (0, 1]: the log is finite
    const double v = Uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2 * 3.14159265358979323846 * v);
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace flotilla
