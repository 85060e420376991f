#pragma once
// PNG / JPEG encoding of texture atlases for the exporters (OpenCV's imgcodecs: libpng and
// libjpeg-turbo on Debian). Images are RGB (or grey) Image8, row 0 = top of the image.

#include <cstdint>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/result.h"

namespace headbooth::pipeline::exporter {

enum class TextureFormat { Png, Jpeg };

struct TextureEncoding {
    TextureFormat format = TextureFormat::Jpeg;
    int jpegQuality = 90;    ///< 1..100
    int pngCompression = 1;  ///< zlib level 0..9; 1 is ~3x faster than 6 at ~10 % larger files
};

/// "image/png" or "image/jpeg".
const char* mimeType(TextureFormat format);
/// ".png" or ".jpg".
const char* fileExtension(TextureFormat format);
/// Parses "png", "jpeg" or "jpg" (case-insensitive). Error "BadOption" otherwise.
Result<TextureFormat> parseTextureFormat(const std::string& name);

/// Encodes an RGB or grey image. `what` names the image in error messages ("base colour").
/// Errors: "EmptyTexture" (no pixels), "BadTexture" (channel count / size mismatch),
/// "BadOption" (quality out of range), "EncodeFailed".
Result<std::vector<std::uint8_t>> encodeTexture(const core::Image8& image,
                                                const TextureEncoding& encoding,
                                                const std::string& what);

/// Decodes PNG/JPEG bytes into RGB (3 channels). Error "CorruptImage".
Result<core::Image8> decodeTexture(const std::uint8_t* data, std::size_t size,
                                   const std::string& what);

}  // namespace headbooth::pipeline::exporter
