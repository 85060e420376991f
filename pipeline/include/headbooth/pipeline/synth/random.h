#pragma once
// Portable, seeded randomness for the synthetic fixtures. The standard library's distributions
// (std::normal_distribution, ...) are implementation-defined, so the same seed could give other
// people on another libstdc++; here only std::mt19937_64 (fully specified by the standard) is used
// and every distribution is written out, so a seed gives byte-identical fixtures everywhere.

#include <cstdint>
#include <random>

namespace headbooth::pipeline::synth {

class Rng {
  public:
    explicit Rng(std::uint64_t seed) : engine_(seed) {}

    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform integer in [lo, hi] (hi - lo small; the modulo bias is below 2^-50).
    int uniformInt(int lo, int hi) {
        return lo + static_cast<int>(engine_() % static_cast<std::uint64_t>(hi - lo + 1));
    }
    /// Standard normal by the Box–Muller transform (both values used).
    double normal();
    double normal(double mean, double sigma) { return mean + sigma * normal(); }
    /// Normal clamped to mean ± k·sigma, so a rare draw never yields an implausible person.
    double clampedNormal(double mean, double sigma, double k = 2.0);
    std::uint64_t next() { return engine_(); }

  private:
    std::mt19937_64 engine_;
    bool haveSpare_ = false;
    double spare_ = 0.0;
};

/// Stateless integer hash (splitmix64 finaliser) used for per-texel / per-pixel noise, so noise
/// is independent of evaluation order and threads.
inline std::uint64_t hash64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}
inline std::uint64_t hash64(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) {
    return hash64(a ^ hash64(b ^ hash64(c)));
}
/// Uniform in [0, 1) from a hash of (seed, x, y).
inline double hashUnit(std::uint64_t seed, std::int64_t x, std::int64_t y) {
    return static_cast<double>(
               hash64(seed, static_cast<std::uint64_t>(x), static_cast<std::uint64_t>(y)) >> 11) *
           0x1.0p-53;
}

/// Smooth value noise in [0, 1) on the integer lattice of (x, y) (cubic Hermite interpolation).
double valueNoise(std::uint64_t seed, double x, double y);
/// Fractal sum of value noise: `octaves` octaves, each twice the frequency and `gain` the
/// amplitude of the previous, normalised to [0, 1).
double fbm(std::uint64_t seed, double x, double y, int octaves, double gain = 0.5);

}  // namespace headbooth::pipeline::synth
