#include "headbooth/pipeline/export/texture_codec.h"

#include <algorithm>
#include <cctype>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"

namespace headbooth::pipeline::exporter {

const char* mimeType(TextureFormat format) {
    return format == TextureFormat::Png ? "image/png" : "image/jpeg";
}

const char* fileExtension(TextureFormat format) {
    return format == TextureFormat::Png ? ".png" : ".jpg";
}

Result<TextureFormat> parseTextureFormat(const std::string& name) {
    std::string n = name;
    std::transform(n.begin(), n.end(), n.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (n == "png") return TextureFormat::Png;
    if (n == "jpeg" || n == "jpg") return TextureFormat::Jpeg;
    return makeError("BadOption", "texture format '" + name + "': use \"png\" or \"jpeg\"");
}

Result<std::vector<std::uint8_t>> encodeTexture(const core::Image8& image,
                                                const TextureEncoding& encoding,
                                                const std::string& what) {
    if (image.empty() || image.width <= 0 || image.height <= 0)
        return makeError("EmptyTexture", what + ": the texture has no pixels");
    if (image.channels != 1 && image.channels != 3)
        return makeError("BadTexture", what + ": " + std::to_string(image.channels) +
                                           " channels; expected 1 (grey) or 3 (RGB)");
    if (image.data.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
        return makeError("BadTexture", what + ": pixel buffer does not match " +
                                           std::to_string(image.width) + "x" +
                                           std::to_string(image.height));
    std::vector<int> params;
    const char* ext = fileExtension(encoding.format);
    if (encoding.format == TextureFormat::Jpeg) {
        if (encoding.jpegQuality < 1 || encoding.jpegQuality > 100)
            return makeError("BadOption", what + ": JPEG quality " +
                                              std::to_string(encoding.jpegQuality) +
                                              " is outside 1..100");
        params = {cv::IMWRITE_JPEG_QUALITY, encoding.jpegQuality};
    } else {
        if (encoding.pngCompression < 0 || encoding.pngCompression > 9)
            return makeError("BadOption", what + ": PNG compression " +
                                              std::to_string(encoding.pngCompression) +
                                              " is outside 0..9");
        params = {cv::IMWRITE_PNG_COMPRESSION, encoding.pngCompression};
    }
    std::vector<std::uint8_t> bytes;
    try {
        // Header over the const buffer; cvtColor writes a new BGR Mat for OpenCV's encoders.
        const int type = image.channels == 3 ? CV_8UC3 : CV_8UC1;
        const cv::Mat rgb(image.height, image.width, type,
                          const_cast<std::uint8_t*>(image.data.data()));
        cv::Mat src;  // a fresh Mat: converting into `rgb` would swap the caller's pixels
        if (image.channels == 3)
            cv::cvtColor(rgb, src, cv::COLOR_RGB2BGR);
        else
            src = rgb;
        if (!cv::imencode(ext, src, bytes, params))
            return makeError("EncodeFailed", what + ": " + ext + " encoding failed");
    } catch (const cv::Exception& e) {
        return makeError("EncodeFailed", what + ": " + e.what());
    }
    return bytes;
}

Result<core::Image8> decodeTexture(const std::uint8_t* data, std::size_t size,
                                   const std::string& what) {
    if (data == nullptr || size == 0) return makeError("CorruptImage", what + ": no image bytes");
    cv::Mat mat;
    try {
        const cv::Mat buf(1, static_cast<int>(size), CV_8UC1, const_cast<std::uint8_t*>(data));
        mat = cv::imdecode(buf, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        return makeError("CorruptImage", what + ": cannot decode: " + e.what());
    }
    if (mat.empty()) return makeError("CorruptImage", what + ": not a decodable PNG or JPEG");
    return core::fromMat8(mat);
}

}  // namespace headbooth::pipeline::exporter
