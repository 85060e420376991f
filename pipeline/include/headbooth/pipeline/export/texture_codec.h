#pragma once
// PNG / JPEG encoding of texture atlases for the exporters. JPEG goes straight to libjpeg-turbo
// (RGB input without a BGR copy, and 4:4:4 chroma for normal maps, which OpenCV 4.6 cannot
// select); PNG goes through OpenCV's imgcodecs (libpng). Images are RGB (or grey) Image8,
// row 0 = top of the image.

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
    /// JPEG 4:2:0 chroma subsampling (true) or full-resolution 4:4:4 (false). Albedo hides
    /// subsampling; a normal map stores X/Y/Z in R/G/B, so subsampling would blur directions.
    bool chromaSubsampling = true;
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
