#pragma once
// Owning, interleaved, row-major images. Pixel (x, y): origin top-left, x right, y down.
// Colour images are RGB (not OpenCV's BGR); conversions live in image_cv.h only.

#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "headbooth/result.h"

namespace headbooth::pipeline::core {

/// std::allocator, except that an element constructed without a value is default-initialised
/// (for pixels: left uninitialised) instead of value-initialised (zeroed). Filling or copying
/// constructs with a value as usual. Buffers that a step overwrites completely (or zeroes where
/// and when it writes them, on its own threads) skip the serial zero fill of std::vector(n):
/// 48 MB for one 2048² float RGB map.
template <typename T>
struct DefaultInitAllocator : std::allocator<T> {
    template <typename U>
    struct rebind {
        using other = DefaultInitAllocator<U>;
    };
    DefaultInitAllocator() = default;
    template <typename U>
    DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
    template <typename U>
    void construct(U* p) noexcept(std::is_nothrow_default_constructible_v<U>) {
        ::new (static_cast<void*>(p)) U;
    }
    template <typename U, typename... Args>
    void construct(U* p, Args&&... args) {
        ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
    }
};

/// Tag of the constructors that leave the elements uninitialised (see DefaultInitAllocator).
struct Uninitialised {};

template <typename T>
struct Image {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<T, DefaultInitAllocator<T>> data;

    Image() = default;
    Image(int w, int h, int c, T fill = T{})
        : width(w), height(h), channels(c), data(static_cast<std::size_t>(w) * h * c, fill) {}
    /// Pixels uninitialised: for images the caller writes completely.
    Image(int w, int h, int c, Uninitialised)
        : width(w), height(h), channels(c), data(static_cast<std::size_t>(w) * h * c) {}

    bool empty() const { return data.empty(); }
    T* row(int y) { return data.data() + static_cast<std::size_t>(y) * width * channels; }
    const T* row(int y) const {
        return data.data() + static_cast<std::size_t>(y) * width * channels;
    }
    T& at(int x, int y, int c = 0) { return row(y)[static_cast<std::size_t>(x) * channels + c]; }
    const T& at(int x, int y, int c = 0) const {
        return row(y)[static_cast<std::size_t>(x) * channels + c];
    }
};

using Image8 = Image<std::uint8_t>;  ///< 0..255, 1 (grey/mask) or 3 (RGB) channels
using ImageF = Image<float>;         ///< linear values, usually 0..1

/// What the file header says, read without decoding the pixels.
struct ImageHeader {
    std::int64_t width = 0, height = 0;
};
/// The checks readImage makes before decoding — the file exists, is a PNG or JPEG with a
/// non-zero size within maxPixels, a JPEG ends with its end-of-image marker — in a few
/// microseconds, so a command can refuse bad input before loading its models. Same errors.
Result<ImageHeader> probeImage(const std::string& path, std::int64_t maxPixels = 100'000'000);
/// Reads a PNG or JPEG as RGB (or grey when `grey`). Errors: "NotFound", "CorruptImage",
/// "TooLarge" (more than maxPixels, checked from the header before decoding).
Result<Image8> readImage(const std::string& path, bool grey = false,
                         std::int64_t maxPixels = 100'000'000);
/// Writes PNG (or JPEG by extension, quality 1..100) atomically: temp file + rename.
Result<void> writeImage(const std::string& path, const Image8& image, int jpegQuality = 92);

}  // namespace headbooth::pipeline::core
