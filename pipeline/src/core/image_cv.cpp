#include "headbooth/pipeline/core/image_cv.h"

#include <cstring>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace headbooth::pipeline::core {

namespace {

template <typename T>
cv::Mat toMatImpl(const Image<T>& image, int depth) {
    if (image.empty()) return {};
    const int type = CV_MAKETYPE(depth, image.channels);
    cv::Mat wrapped(image.height, image.width, type, const_cast<T*>(image.data.data()));
    cv::Mat out;
    if (image.channels == 3)
        cv::cvtColor(wrapped, out, cv::COLOR_RGB2BGR);
    else if (image.channels == 4)
        cv::cvtColor(wrapped, out, cv::COLOR_RGBA2BGRA);
    else
        out = wrapped.clone();
    return out;
}

template <typename T>
Image<T> fromMatImpl(const cv::Mat& mat, int depth) {
    if (mat.empty()) return {};
    if (mat.depth() != depth) throw std::invalid_argument("fromMat: unexpected cv::Mat depth");
    // The channel swap writes straight into the image's buffer (a Mat header over it), not
    // into a temporary that is then copied: one pass over the pixels instead of two.
    Image<T> out(mat.cols, mat.rows, mat.channels());
    cv::Mat dst(mat.rows, mat.cols, mat.type(), out.data.data());
    if (mat.channels() == 3)
        cv::cvtColor(mat, dst, cv::COLOR_BGR2RGB);
    else if (mat.channels() == 4)
        cv::cvtColor(mat, dst, cv::COLOR_BGRA2RGBA);
    else
        mat.copyTo(dst);
    return out;
}

}  // namespace

cv::Mat toMat(const Image8& image) {
    return toMatImpl(image, CV_8U);
}
cv::Mat toMat(const ImageF& image) {
    return toMatImpl(image, CV_32F);
}

Image8 fromMat8(const cv::Mat& mat) {
    if (mat.depth() == CV_8U) return fromMatImpl<std::uint8_t>(mat, CV_8U);
    cv::Mat converted;
    mat.convertTo(converted, CV_8U);
    return fromMatImpl<std::uint8_t>(converted, CV_8U);
}

ImageF fromMatF(const cv::Mat& mat) {
    if (mat.depth() == CV_32F) return fromMatImpl<float>(mat, CV_32F);
    cv::Mat converted;
    mat.convertTo(converted, CV_32F, mat.depth() == CV_8U ? 1.0 / 255.0 : 1.0);
    return fromMatImpl<float>(converted, CV_32F);
}

cv::Mat wrap(Image8& image) {
    return cv::Mat(image.height, image.width, CV_8UC(image.channels), image.data.data());
}
cv::Mat wrap(ImageF& image) {
    return cv::Mat(image.height, image.width, CV_32FC(image.channels), image.data.data());
}

}  // namespace headbooth::pipeline::core
