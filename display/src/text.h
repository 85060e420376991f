#pragma once
// Internal: FreeType text for the booth screens. Glyphs are rasterised on demand per pixel size
// into a single-channel atlas texture (shelf packing); when an atlas fills up it is cleared and
// refilled, which only costs re-rasterising the glyphs still in use.

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "gl_util.h"
#include "headbooth/result.h"

namespace headbooth::display::detail {

/// A glyph quad in pixels (origin top-left) with its atlas UVs.
struct GlyphQuad {
    float x0, y0, x1, y1;
    float u0, v0, u1, v1;
};

std::vector<char32_t> decodeUtf8(std::string_view s);

class Font {
  public:
    static Result<std::unique_ptr<Font>> load(const std::string& path);
    ~Font();
    Font(const Font&) = delete;
    Font& operator=(const Font&) = delete;

    /// Advance width of one line in pixels at `pixelSize`.
    float measure(std::string_view text, int pixelSize);
    /// Quads for one line whose baseline starts at (x, y); binds nothing. Returns the atlas
    /// texture name the quads refer to.
    GLuint layout(std::string_view text, int pixelSize, float x, float y,
                  std::vector<GlyphQuad>& out);
    /// Splits into lines no wider than maxWidth (breaking at spaces; explicit '\n' kept).
    std::vector<std::string> wrap(std::string_view text, int pixelSize, float maxWidth);
    float ascender(int pixelSize);  ///< pixels above the baseline
    float lineHeight(int pixelSize);

    struct Impl;

  private:
    explicit Font(std::unique_ptr<Impl> impl);
    std::unique_ptr<Impl> impl_;
};

}  // namespace headbooth::display::detail
