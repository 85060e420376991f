#pragma once
// UTF-8 checks for bytes that cross a trust boundary (config files, session manifests, file
// names): JSON writers and HTML pages need valid UTF-8, and a file name is any bytes.

#include <cstddef>
#include <string>
#include <string_view>

namespace headbooth {

/// Offset of the first byte that is not part of a valid UTF-8 sequence, or npos if all of `s`
/// is valid. Rejects overlong forms, surrogates and code points above U+10FFFF.
std::size_t firstInvalidUtf8(std::string_view s);

/// `s` with each byte that is not part of a valid UTF-8 sequence replaced by U+FFFD.
std::string validUtf8(std::string_view s);

}  // namespace headbooth
