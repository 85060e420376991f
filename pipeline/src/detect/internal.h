#pragma once
// Helpers shared by the detect stage's translation units (not part of the public API).
// OpenCV matrices here are BGR (colour) or CV_8UC1 (grey, masks with 0/255).

#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "headbooth/pipeline/detect/detect.h"

namespace headbooth::pipeline::detect::internal {

/// Skin-tone mask (seed 2 §3.2, Fig. 6): a pixel is skin when its (Cr, Cb) lies in the skin
/// region of the CrCb plane, held as a 256×256 lookup table built once per process.
cv::Mat skinMask(const cv::Mat& bgr);

/// Checks size and contrast shared by both views. `camera` names the view in the message.
Result<void> checkImage(const Image8& rgb, const std::string& camera, const DetectParams& params);

/// Largest 8-connected component of a 0/255 mask (empty mask stays empty).
cv::Mat largestComponent(const cv::Mat& mask);
/// Component of `mask` containing `seed` (or the largest when the seed is outside the mask).
cv::Mat componentAt(const cv::Mat& mask, cv::Point seed);
/// Fills holes (background regions not connected to the image border).
cv::Mat fillHoles(const cv::Mat& mask);
/// Outer contour of the largest blob, as pixel positions.
std::vector<cv::Point> outerContour(const cv::Mat& mask);

Box toBox(const cv::Rect& r);
cv::Rect toRect(const Box& b);

/// Face candidates ranked the way detectFront picks one: area × centrality (1 at the image
/// centre, falling linearly to 0.3 at the corners).
double faceRank(const cv::Rect& box, cv::Size image);

/// Classic (seed 2) front detector: Haar face + eyes, CrCb skin, geometric priors for nose and
/// mouth. `box` restricts the search when given (non-empty). Fills landmarks as documented on
/// FrontDetection.
Result<FrontDetection> classicFront(const cv::Mat& bgr, const cv::Mat& grey,
                                    const DetectParams& params, std::vector<Warning>& warnings);

/// Loads the Haar cascades of `dir` now. Errors: ModelMissing (message names the path).
Result<void> preloadHaar(const std::string& dir);

}  // namespace headbooth::pipeline::detect::internal
