#pragma once
// The repository's one FNV-1a (64-bit) hash (header only): the pipeline's config hash, the
// batch runner's shards and the test fixtures' cache keys.

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace headbooth {

/// FNV-1a 64 offset basis: the hash of no bytes, and the start of an incremental hash.
inline constexpr std::uint64_t kFnv1aBasis = 1469598103934665603ull;

/// Continues the FNV-1a 64 hash `h` over `bytes`.
inline std::uint64_t fnv1a(std::string_view bytes, std::uint64_t h = kFnv1aBasis) {
    for (unsigned char c : bytes) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return h;
}

/// A hash as 16 lower-case hex digits.
inline std::string hex16(std::uint64_t h) {
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return buf;
}

}  // namespace headbooth
