#pragma once
// Small helpers of the V4L2 backend (internal header).

#include <cstdint>
#include <cstring>
#include <string>

namespace headbooth::capture::detail {

/// A V4L2 pixel format code as its four characters ("YUYV", "MJPG").
inline std::string fourccString(std::uint32_t f) {
    std::string s(4, ' ');
    for (int i = 0; i < 4; ++i) s[i] = static_cast<char>((f >> (8 * i)) & 0xFF);
    return s;
}

inline std::string errnoText(int err) {
    return std::string(std::strerror(err));
}

}  // namespace headbooth::capture::detail
