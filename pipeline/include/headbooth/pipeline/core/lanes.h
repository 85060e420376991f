#pragma once
// Four-lane float vectors for per-texel loops (the normal map, core/normal_map.h, and the
// texture stage; GCC / Clang vector extensions: SSE2 on x86-64, NEON on AArch64, plain scalar code
// elsewhere). Every operation is the IEEE operation of the scalar code, lane by lane, so vectorised
// loops give the same bits as the scalar loops they replace (no fused multiply-add:
// -ffp-contract=off on AArch64, CMakeLists.txt).

#include <cmath>
#include <cstdint>
#include <cstring>

namespace headbooth::pipeline::core::lanes {

typedef float V4f __attribute__((vector_size(16)));
typedef float V2f __attribute__((vector_size(8)));
typedef double V2d __attribute__((vector_size(16)));
typedef std::int32_t V2i __attribute__((vector_size(8)));
typedef std::int32_t V4i __attribute__((vector_size(16)));
typedef std::uint8_t V4b __attribute__((vector_size(4)));

inline V4f load(const float* p) {
    V4f v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
inline void store(float* p, V4f v) {
    std::memcpy(p, &v, sizeof v);
}
inline V4f splat(float s) {
    return V4f{s, s, s, s};
}

/// std::clamp(v, 0, 1) per lane (NaN stays NaN, as with std::clamp).
inline V4f clamp01(V4f v) {
    v = v < 0.f ? splat(0.f) : v;
    return 1.f < v ? splat(1.f) : v;
}

/// toByte (texture_maps.h) of four values in [0, 1] (NaN → 0): the float product by 255,
/// then + 0.5 and truncation in double, two lanes at a time.
inline V4b bytesOfUnit(V4f v) {
    const V4f f = v * 255.f;
    const V2d lo = __builtin_convertvector(__builtin_shufflevector(f, f, 0, 1), V2d) + 0.5;
    const V2d hi = __builtin_convertvector(__builtin_shufflevector(f, f, 2, 3), V2d) + 0.5;
    V4i i = __builtin_shufflevector(__builtin_convertvector(lo, V2i),
                                    __builtin_convertvector(hi, V2i), 0, 1, 2, 3);
    // NaN converts to an unspecified integer: 0 like toByte (NaN lanes are not ≥ 0).
    i = f >= 0.f ? i : V4i{};
    return __builtin_convertvector(i, V4b);
}

/// std::sqrt per lane.
inline V4f sqrt(V4f x) {
    return V4f{std::sqrt(x[0]), std::sqrt(x[1]), std::sqrt(x[2]), std::sqrt(x[3])};
}

/// 1 / std::sqrt(x) per lane.
inline V4f invSqrt(V4f x) {
    return 1.f / sqrt(x);
}

}  // namespace headbooth::pipeline::core::lanes
