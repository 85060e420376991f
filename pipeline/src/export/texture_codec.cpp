#include "headbooth/pipeline/export/texture_codec.h"

#include <algorithm>
#include <cctype>
#include <csetjmp>
#include <cstdio>

#include <jpeglib.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image_cv.h"

namespace headbooth::pipeline::exporter {

namespace {

struct JpegErrorManager {
    jpeg_error_mgr base;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

void jpegErrorExit(j_common_ptr cinfo) {
    auto* err = reinterpret_cast<JpegErrorManager*>(cinfo->err);
    (*cinfo->err->format_message)(cinfo, err->message);
    std::longjmp(err->jump, 1);
}

// libjpeg(-turbo) compression into memory. No C++ objects with destructors live between setjmp
// and a possible longjmp.
Result<std::vector<std::uint8_t>> encodeJpeg(const core::Image8& image, int quality, bool subsample,
                                             const std::string& what) {
    jpeg_compress_struct cinfo{};
    JpegErrorManager err{};
    unsigned char* buffer = nullptr;
    unsigned long size = 0;
    cinfo.err = jpeg_std_error(&err.base);
    err.base.error_exit = jpegErrorExit;
    if (setjmp(err.jump)) {
        jpeg_destroy_compress(&cinfo);
        std::free(buffer);
        return makeError(Errc::EncodeFailed, what + ": JPEG encoding failed: " + err.message);
    }
    jpeg_create_compress(&cinfo);
    jpeg_mem_dest(&cinfo, &buffer, &size);
    cinfo.image_width = static_cast<JDIMENSION>(image.width);
    cinfo.image_height = static_cast<JDIMENSION>(image.height);
    cinfo.input_components = image.channels;
    cinfo.in_color_space = image.channels == 3 ? JCS_RGB : JCS_GRAYSCALE;
    jpeg_set_defaults(&cinfo);
    jpeg_set_quality(&cinfo, quality, TRUE);
    if (image.channels == 3 && !subsample)
        for (int c = 0; c < 3; ++c)
            cinfo.comp_info[c].h_samp_factor = cinfo.comp_info[c].v_samp_factor = 1;
    cinfo.dct_method = JDCT_ISLOW;
    jpeg_start_compress(&cinfo, TRUE);
    const std::size_t stride = static_cast<std::size_t>(image.width) * image.channels;
    while (cinfo.next_scanline < cinfo.image_height) {
        JSAMPROW row = const_cast<JSAMPROW>(image.data.data() + cinfo.next_scanline * stride);
        jpeg_write_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_compress(&cinfo);
    jpeg_destroy_compress(&cinfo);
    std::vector<std::uint8_t> out(buffer, buffer + size);
    std::free(buffer);
    return out;
}

}  // namespace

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
    return makeError(Errc::BadOption, "texture format '" + name + "': use \"png\" or \"jpeg\"");
}

Result<std::vector<std::uint8_t>> encodeTexture(const core::Image8& image,
                                                const TextureEncoding& encoding,
                                                const std::string& what) {
    if (image.empty() || image.width <= 0 || image.height <= 0)
        return makeError(Errc::EmptyTexture, what + ": the texture has no pixels");
    if (image.channels != 1 && image.channels != 3)
        return makeError(Errc::BadTexture, what + ": " + std::to_string(image.channels) +
                                               " channels; expected 1 (grey) or 3 (RGB)");
    if (image.data.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
        return makeError(Errc::BadTexture, what + ": pixel buffer does not match " +
                                               std::to_string(image.width) + "x" +
                                               std::to_string(image.height));
    std::vector<int> params;
    const char* ext = fileExtension(encoding.format);
    if (encoding.format == TextureFormat::Jpeg) {
        if (encoding.jpegQuality < 1 || encoding.jpegQuality > 100)
            return makeError(Errc::BadOption, what + ": JPEG quality " +
                                                  std::to_string(encoding.jpegQuality) +
                                                  " is outside 1..100");
        return encodeJpeg(image, encoding.jpegQuality, encoding.chromaSubsampling, what);
    } else {
        if (encoding.pngCompression < 0 || encoding.pngCompression > 9)
            return makeError(Errc::BadOption, what + ": PNG compression " +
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
            return makeError(Errc::EncodeFailed, what + ": " + ext + " encoding failed");
    } catch (const cv::Exception& e) {
        return makeError(Errc::EncodeFailed, what + ": " + e.what());
    }
    return bytes;
}

Result<core::Image8> decodeTexture(const std::uint8_t* data, std::size_t size,
                                   const std::string& what) {
    if (data == nullptr || size == 0)
        return makeError(Errc::CorruptImage, what + ": no image bytes");
    cv::Mat mat;
    try {
        const cv::Mat buf(1, static_cast<int>(size), CV_8UC1, const_cast<std::uint8_t*>(data));
        mat = cv::imdecode(buf, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        return makeError(Errc::CorruptImage, what + ": cannot decode: " + e.what());
    }
    if (mat.empty()) return makeError(Errc::CorruptImage, what + ": not a decodable PNG or JPEG");
    return core::fromMat8(mat);
}

}  // namespace headbooth::pipeline::exporter
