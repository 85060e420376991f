#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <opencv2/imgcodecs.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "jpeg_check.h"

namespace headbooth::pipeline::core {

namespace fs = std::filesystem;

namespace {

// Reads the pixel dimensions from a PNG or JPEG header without decoding, so that a huge image is
// refused before it costs memory. Returns false if the header is not recognised.
bool peekSize(const std::string& path, std::int64_t& w, std::int64_t& h) {
    std::ifstream in(path, std::ios::binary);
    unsigned char head[24] = {};
    in.read(reinterpret_cast<char*>(head), sizeof head);
    if (in.gcount() >= 24 && head[0] == 0x89 && head[1] == 'P' && head[2] == 'N' &&
        head[3] == 'G') {
        w = (std::int64_t(head[16]) << 24) | (head[17] << 16) | (head[18] << 8) | head[19];
        h = (std::int64_t(head[20]) << 24) | (head[21] << 16) | (head[22] << 8) | head[23];
        return true;
    }
    if (in.gcount() < 2 || head[0] != 0xFF || head[1] != 0xD8) return false;
    in.clear();
    in.seekg(2);
    for (;;) {  // walk JPEG markers to the first SOFn
        int c = in.get();
        while (c != EOF && c != 0xFF) c = in.get();
        while (c == 0xFF) c = in.get();
        if (c == EOF) return false;
        const int marker = c;
        unsigned char len[2];
        if (!in.read(reinterpret_cast<char*>(len), 2)) return false;
        const int segment = (len[0] << 8) | len[1];
        const bool sof =
            marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
        if (sof) {
            unsigned char sofData[5];
            if (!in.read(reinterpret_cast<char*>(sofData), 5)) return false;
            h = (sofData[1] << 8) | sofData[2];
            w = (sofData[3] << 8) | sofData[4];
            return true;
        }
        if (segment < 2) return false;
        in.seekg(segment - 2, std::ios::cur);
    }
}

}  // namespace

Result<ImageHeader> probeImage(const std::string& path, std::int64_t maxPixels) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return makeError(Errc::NotFound, path + ": no such file");
    if (fs::is_directory(path, ec))
        return makeError(Errc::NotFound, path + ": is a directory, not an image");
    // Opened without blocking (a FIFO would hang the read) and checked: a photo the process may
    // not read is "Unreadable" with the reason, not a corrupt image.
    if (const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY); fd < 0) {
        return makeError(Errc::Unreadable, path + ": cannot read: " + std::strerror(errno));
    } else {
        struct stat st {};
        const bool regular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
        ::close(fd);
        if (!regular) return makeError(Errc::Unreadable, path + ": not a regular file");
    }
    const auto size = fs::file_size(path, ec);
    if (ec) return makeError(Errc::Unreadable, path + ": " + ec.message());
    if (size == 0) return makeError(Errc::CorruptImage, path + ": the file is empty (0 bytes)");
    std::int64_t w = 0, h = 0;
    if (!peekSize(path, w, h))
        return makeError(Errc::CorruptImage,
                         path + ": not a PNG or JPEG image (unrecognised header)");
    if (w <= 0 || h <= 0)
        return makeError(Errc::CorruptImage, path + ": the header gives a zero image size");
    if (w * h > maxPixels)
        return makeError(Errc::TooLarge, path + ": " + std::to_string(w) + "x" + std::to_string(h) +
                                             " pixels is over the limit of " +
                                             std::to_string(maxPixels));
    // libjpeg decodes a truncated JPEG with a warning (grey rows where data is missing): refuse a
    // file that has no end-of-image marker (FF D9) in its last bytes instead.
    if (std::ifstream in(path, std::ios::binary); in && in.get() == 0xFF && in.get() == 0xD8) {
        const auto tail = static_cast<std::streamoff>(std::min<std::uintmax_t>(size, 64));
        in.seekg(-tail, std::ios::end);
        std::string last(static_cast<std::size_t>(tail), '\0');
        in.read(last.data(), tail);
        if (last.find("\xFF\xD9") == std::string::npos)
            return makeError(Errc::CorruptImage,
                             path + ": truncated JPEG (no end-of-image marker)");
        in.close();
        // Damaged data in the middle decodes too, with a warning only: check it.
        if (auto ok = detail::checkJpegData(path); !ok) return ok.error();
    }
    return ImageHeader{w, h};
}

Result<Image8> readImage(const std::string& path, bool grey, std::int64_t maxPixels) {
    if (auto header = probeImage(path, maxPixels); !header) return header.error();
    cv::Mat mat;
    try {
        mat = cv::imread(path, grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
        return makeError(Errc::CorruptImage, path + ": cannot decode: " + e.what());
    }
    if (mat.empty())
        return makeError(Errc::CorruptImage, path + ": cannot decode (truncated or corrupt)");
    return fromMat8(mat);
}

Result<void> writeImage(const std::string& path, const Image8& image, int jpegQuality) {
    if (image.empty())
        return makeError(Errc::EmptyImage, path + ": refusing to write an empty image");
    const fs::path target(path);
    std::string ext = target.extension().string();
    for (auto& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    std::vector<int> params;
    if (ext == ".jpg" || ext == ".jpeg")
        params = {cv::IMWRITE_JPEG_QUALITY, jpegQuality};
    else if (ext == ".png")
        params = {cv::IMWRITE_PNG_COMPRESSION, 1};  // zlib 1: ~2x faster than 3, ~5 % larger
    else
        return makeError(Errc::Unsupported, path + ": write PNG (.png) or JPEG (.jpg)");
    std::vector<unsigned char> bytes;
    try {
        if (!cv::imencode(ext, toMat(image), bytes, params))
            return makeError(Errc::EncodeFailed, path + ": image encoding failed");
    } catch (const cv::Exception& e) {
        return makeError(Errc::EncodeFailed, path + ": " + e.what());
    }
    const fs::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp");
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) return makeError(Errc::WriteFailed, tmp.string() + ": cannot open for writing");
        out.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
        out.flush();
        if (!out) {
            out.close();
            std::error_code ignore;
            fs::remove(tmp, ignore);
            return makeError(Errc::WriteFailed, path + ": write failed (disk full?)");
        }
    }
    std::error_code ec;
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return makeError(Errc::WriteFailed, path + ": cannot rename into place");
    }
    return {};
}

}  // namespace headbooth::pipeline::core
