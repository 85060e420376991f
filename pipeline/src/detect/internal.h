#pragma once
// Helpers shared by the detect stage's translation units (not part of the public API).
// OpenCV matrices here are BGR (colour) or CV_8UC1 (grey, masks with 0/255).

#include <optional>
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

/// Full-resolution boundary of a GrabCut mask computed on `small` (the region `roiBgr`
/// downscaled by `s`): pixels of the uncertain band are tested against the local background
/// statistics. Returns a roi-sized 0/255 mask.
cv::Mat refineBoundary(const cv::Mat& roiBgr, const cv::Mat& small, const cv::Mat& fgSmall,
                       double s);
/// Background-plate difference mask of `bgr` against the plate. Errors: PlateMismatch (the
/// plate's size differs; `cam` names the camera in the message).
Result<cv::Mat> plateHead(const cv::Mat& bgr, const Image8& plate, const std::string& cam,
                          const DetectParams& params);
/// Neck line: rows more than maxNeckBelowChin face heights below the chin, or from where the
/// silhouette widens into shoulders, are cut. Returns the first removed row or -1.
int cutNeck(cv::Mat& mask, double chinY, double faceH, const DetectParams& params);
/// The end of segmentHead shared by both views: cuts the neck line (cutNeck), keeps the largest
/// blob of `mask` (in `work` coordinates) and fills `sil`'s neck line, contour and box (image
/// pixels). Errors: NoHead (nothing left).
Result<void> outlineSilhouette(cv::Mat& mask, const cv::Rect& work, double chinY, double faceH,
                               const std::string& cam, const DetectParams& params, Silhouette& sil);
/// segmentHead for the profile view (silhouette_profile.cpp).
Result<Silhouette> segmentProfileHead(const Image8& rgb, const SegmentHints& hints,
                                      const DetectParams& params, std::vector<Warning>& warnings);

/// The tragus of a profile (profile_tragus.cpp): the anterior rim of the concha, searched
/// behind `pronasale` (image pixels) at ear height. nullopt when no ear hollow is visible.
std::optional<Landmark> findTragus(const cv::Mat& bgr, const Eigen::Vector2d& pronasale,
                                   double headHeight, bool noseLeft);

/// Loads the Haar cascades of `dir` now. Errors: ModelMissing (message names the path).
Result<void> preloadHaar(const std::string& dir);

}  // namespace headbooth::pipeline::detect::internal
