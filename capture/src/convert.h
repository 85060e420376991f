#pragma once
// Pixel conversions shared by the backends (internal header).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "headbooth/result.h"

namespace headbooth::capture::detail {

/// YUYV 4:2:2 (BT.601 limited range) to packed BGR (bgr = true) or RGB.
void yuyvToPacked(const std::uint8_t* src, int width, int height, int srcStride, bool bgr,
                  std::uint8_t* dst);

/// Decodes one MJPEG buffer into packed BGR with libjpeg-turbo. Any decoder warning (truncated
/// data, bad Huffman code) counts as corrupt: error BadFrame. Size must match width×height
/// when those are > 0.
Result<std::vector<std::uint8_t>> decodeMjpeg(const std::uint8_t* data, std::size_t size, int width,
                                              int height, int* outWidth, int* outHeight);

}  // namespace headbooth::capture::detail
