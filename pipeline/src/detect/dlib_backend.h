#pragma once
// Private seam around dlib, so that dlib's (very slow to compile) headers are included by
// dlib_backend.cpp alone.

#include <array>
#include <vector>

#include <opencv2/core.hpp>

#include "headbooth/result.h"

namespace headbooth::pipeline::detect::dlibwrap {

struct Face {
    cv::Rect box;     ///< in the pixels of the image passed in
    double score;     ///< HOG SVM score (> 0 detected at the default threshold)
    int subDetector;  ///< which of dlib's 5 HOG filters fired (0 frontal, 1/2 left/right turned, …)
};

/// HOG frontal faces in an 8-bit grey image. Uses one detector object per thread (dlib's
/// object_detector is not thread-safe), copied from a process-wide instance.
std::vector<Face> detectFaces(const cv::Mat& grey, double adjustThreshold = 0.0);

/// 68 iBUG landmarks for `box` in `grey` (full resolution). The shape predictor is loaded once
/// per process (thread-safe) from HEADBOOTH_DLIB_MODEL. Errors: ModelMissing.
Result<std::array<cv::Point2f, 68>> landmarks68(const cv::Mat& grey, const cv::Rect& box);

/// Loads the shape predictor now. Errors: ModelMissing.
Result<void> preload();

}  // namespace headbooth::pipeline::detect::dlibwrap
