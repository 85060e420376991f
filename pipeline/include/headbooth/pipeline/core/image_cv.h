#pragma once
// The one place where headbooth images meet OpenCV. Our Image is RGB; cv::Mat colour is BGR.

#include <opencv2/core.hpp>

#include "headbooth/pipeline/core/image.h"

namespace headbooth::pipeline::core {

/// Copy into a cv::Mat (CV_8UC1 / CV_8UC3 BGR, or CV_32FC1 / CV_32FC3 BGR).
cv::Mat toMat(const Image8& image);
cv::Mat toMat(const ImageF& image);
/// Copy from a cv::Mat (8-bit or 32F, 1 or 3 channels; 3-channel input is taken as BGR).
Image8 fromMat8(const cv::Mat& mat);
ImageF fromMatF(const cv::Mat& mat);
/// Zero-copy cv::Mat header over the image's buffer, channel order unchanged (RGB stays RGB).
cv::Mat wrap(Image8& image);
cv::Mat wrap(ImageF& image);

}  // namespace headbooth::pipeline::core
