#include "text.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <algorithm>
#include <cmath>

namespace headbooth::display::detail {

std::vector<char32_t> decodeUtf8(std::string_view s) {
    std::vector<char32_t> out;
    for (std::size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
        if (len == 0 || i + len > s.size()) {  // invalid byte: show U+FFFD and resync
            out.push_back(0xFFFD);
            ++i;
            continue;
        }
        char32_t cp = len == 1 ? c : c & (0x7F >> len);
        for (int k = 1; k < len; ++k)
            cp = (cp << 6) | (static_cast<unsigned char>(s[i + k]) & 0x3F);
        out.push_back(cp);
        i += len;
    }
    return out;
}

namespace {
constexpr int kAtlasSize = 1024;

struct Glyph {
    int x = 0, y = 0, w = 0, h = 0;  // atlas rectangle
    int left = 0, top = 0;           // bitmap offset from the pen (top: above baseline)
    float advance = 0;
    unsigned index = 0;
};

struct SizeCache {
    GlTexture atlas;
    std::map<char32_t, Glyph> glyphs;
    int penX = 1, penY = 1, rowH = 0;
};
}  // namespace

struct Font::Impl {
    FT_Library library = nullptr;
    FT_Face face = nullptr;
    std::map<int, SizeCache> sizes;

    ~Impl() {
        sizes.clear();
        if (face) FT_Done_Face(face);
        if (library) FT_Done_FreeType(library);
    }

    void setSize(int px) { FT_Set_Pixel_Sizes(face, 0, static_cast<FT_UInt>(px)); }

    SizeCache& cache(int px) {
        auto it = sizes.find(px);
        if (it != sizes.end()) return it->second;
        SizeCache& c = sizes[px];
        c.atlas = genTexture();
        glBindTexture(GL_TEXTURE_2D, c.atlas.get());
        std::vector<std::uint8_t> zero(static_cast<std::size_t>(kAtlasSize) * kAtlasSize, 0);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTexImage2D(GL_TEXTURE_2D, 0, GL_R8, kAtlasSize, kAtlasSize, 0, GL_RED, GL_UNSIGNED_BYTE,
                     zero.data());
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        return c;
    }

    const Glyph& glyph(int px, char32_t cp) {
        SizeCache& c = cache(px);
        if (auto it = c.glyphs.find(cp); it != c.glyphs.end()) return it->second;
        setSize(px);
        Glyph g;
        g.index = FT_Get_Char_Index(face, cp);
        if (FT_Load_Glyph(face, g.index, FT_LOAD_RENDER) == 0) {
            const FT_Bitmap& bm = face->glyph->bitmap;
            g.w = static_cast<int>(bm.width);
            g.h = static_cast<int>(bm.rows);
            g.left = face->glyph->bitmap_left;
            g.top = face->glyph->bitmap_top;
            g.advance = static_cast<float>(face->glyph->advance.x) / 64.0f;
            if (g.w > 0 && g.h > 0 && g.w < kAtlasSize - 2 && g.h < kAtlasSize - 2) {
                if (c.penX + g.w + 1 > kAtlasSize) {
                    c.penX = 1;
                    c.penY += c.rowH + 1;
                    c.rowH = 0;
                }
                if (c.penY + g.h + 1 > kAtlasSize) {  // full: start over
                    c.glyphs.clear();
                    c.penX = c.penY = 1;
                    c.rowH = 0;
                    std::vector<std::uint8_t> zero(static_cast<std::size_t>(kAtlasSize) *
                                                   kAtlasSize);
                    glBindTexture(GL_TEXTURE_2D, c.atlas.get());
                    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, kAtlasSize, kAtlasSize, GL_RED,
                                    GL_UNSIGNED_BYTE, zero.data());
                }
                g.x = c.penX;
                g.y = c.penY;
                std::vector<std::uint8_t> rows(static_cast<std::size_t>(g.w) * g.h);
                for (int r = 0; r < g.h; ++r)
                    std::copy_n(bm.buffer + static_cast<std::ptrdiff_t>(r) * bm.pitch, g.w,
                                rows.data() + static_cast<std::size_t>(r) * g.w);
                glBindTexture(GL_TEXTURE_2D, c.atlas.get());
                glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
                glTexSubImage2D(GL_TEXTURE_2D, 0, g.x, g.y, g.w, g.h, GL_RED, GL_UNSIGNED_BYTE,
                                rows.data());
                c.penX += g.w + 1;
                c.rowH = std::max(c.rowH, g.h);
            } else {
                g.w = g.h = 0;
            }
        }
        return c.glyphs[cp] = g;
    }

    float kerning(int px, unsigned prev, unsigned cur) {
        if (!prev || !FT_HAS_KERNING(face)) return 0.0f;
        setSize(px);
        FT_Vector k{};
        FT_Get_Kerning(face, prev, cur, FT_KERNING_DEFAULT, &k);
        return static_cast<float>(k.x) / 64.0f;
    }
};

Font::Font(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Font::~Font() = default;

Result<std::unique_ptr<Font>> Font::load(const std::string& path) {
    auto impl = std::make_unique<Impl>();
    if (FT_Init_FreeType(&impl->library) != 0)
        return makeError(Errc::FontError, "FreeType failed to initialise");
    if (FT_New_Face(impl->library, path.c_str(), 0, &impl->face) != 0)
        return makeError(Errc::FontError, "cannot load font '" + path +
                                              "' (install fonts-dejavu-core or set the font path)");
    return std::unique_ptr<Font>(new Font(std::move(impl)));
}

float Font::measure(std::string_view text, int px) {
    float x = 0;
    unsigned prev = 0;
    for (char32_t cp : decodeUtf8(text)) {
        const Glyph& g = impl_->glyph(px, cp);
        x += impl_->kerning(px, prev, g.index) + g.advance;
        prev = g.index;
    }
    return x;
}

GLuint Font::layout(std::string_view text, int px, float x, float y, std::vector<GlyphQuad>& out) {
    const float inv = 1.0f / kAtlasSize;
    unsigned prev = 0;
    for (char32_t cp : decodeUtf8(text)) {
        const Glyph g = impl_->glyph(px, cp);  // copy: a later glyph may reset the atlas
        x += impl_->kerning(px, prev, g.index);
        prev = g.index;
        if (g.w > 0) {
            const float gx = std::round(x) + g.left, gy = std::round(y) - g.top;
            out.push_back({gx, gy, gx + g.w, gy + g.h, g.x * inv, g.y * inv, (g.x + g.w) * inv,
                           (g.y + g.h) * inv});
        }
        x += g.advance;
    }
    return impl_->cache(px).atlas.get();
}

std::vector<std::string> Font::wrap(std::string_view text, int px, float maxWidth) {
    std::vector<std::string> lines;
    std::size_t start = 0;
    while (start <= text.size()) {
        std::size_t nl = text.find('\n', start);
        std::string_view para = text.substr(start, nl == std::string_view::npos ? nl : nl - start);
        std::string line;
        std::size_t i = 0;
        while (i <= para.size()) {
            std::size_t sp = para.find(' ', i);
            std::string_view word = para.substr(i, sp == std::string_view::npos ? sp : sp - i);
            std::string candidate =
                line.empty() ? std::string(word) : line + " " + std::string(word);
            if (!line.empty() && measure(candidate, px) > maxWidth) {
                lines.push_back(line);
                line = std::string(word);
            } else {
                line = candidate;
            }
            if (sp == std::string_view::npos) break;
            i = sp + 1;
        }
        lines.push_back(line);
        if (nl == std::string_view::npos) break;
        start = nl + 1;
    }
    return lines;
}

float Font::ascender(int px) {
    impl_->setSize(px);
    return static_cast<float>(impl_->face->size->metrics.ascender) / 64.0f;
}

float Font::lineHeight(int px) {
    impl_->setSize(px);
    return static_cast<float>(impl_->face->size->metrics.height) / 64.0f;
}

}  // namespace headbooth::display::detail
