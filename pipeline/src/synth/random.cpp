#include "headbooth/pipeline/synth/random.h"

#include <algorithm>
#include <cmath>

namespace headbooth::pipeline::synth {

double Rng::normal() {
    if (haveSpare_) {
        haveSpare_ = false;
        return spare_;
    }
    double u1 = uniform();
    while (u1 <= 0.0) u1 = uniform();
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * M_PI * u2;
    spare_ = r * std::sin(a);
    haveSpare_ = true;
    return r * std::cos(a);
}

double Rng::clampedNormal(double mean, double sigma, double k) {
    return mean + sigma * std::clamp(normal(), -k, k);
}

double valueNoise(std::uint64_t seed, double x, double y) {
    const double fx = std::floor(x), fy = std::floor(y);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
    const double tx = x - fx, ty = y - fy;
    const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    const double a = hashUnit(seed, ix, iy), b = hashUnit(seed, ix + 1, iy);
    const double c = hashUnit(seed, ix, iy + 1), d = hashUnit(seed, ix + 1, iy + 1);
    return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
}

double fbm(std::uint64_t seed, double x, double y, int octaves, double gain) {
    double sum = 0, amp = 1, norm = 0;
    for (int o = 0; o < octaves; ++o) {
        sum += amp * valueNoise(seed + 7919u * static_cast<std::uint64_t>(o), x, y);
        norm += amp;
        amp *= gain;
        x *= 2.0;
        y *= 2.0;
    }
    return sum / norm;
}

}  // namespace headbooth::pipeline::synth
