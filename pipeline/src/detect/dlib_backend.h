#pragma once
// Private seam around dlib, so that dlib's (very slow to compile) headers are included by
// dlib_backend.cpp alone.

#include <array>
#include <string>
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

/// 68 iBUG landmarks for `box` in `grey` (full resolution), with the shape predictor stored at
/// `modelPath` (config pipeline.detect.shape_predictor). Each model file is loaded once per
/// process (thread-safe) and kept. Errors: ModelMissing (message names the path).
Result<std::array<cv::Point2f, 68>> landmarks68(const cv::Mat& grey, const cv::Rect& box,
                                                const std::string& modelPath);

/// Loads the shape predictor at `modelPath` now. Errors: ModelMissing.
Result<void> preload(const std::string& modelPath);

}  // namespace headbooth::pipeline::detect::dlibwrap
