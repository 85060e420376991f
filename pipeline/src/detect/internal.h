#pragma once
// Helpers shared by the detect stage's translation units (not part of the public API).
// OpenCV matrices here are BGR (colour) or CV_8UC1 (grey, masks with 0/255).

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "headbooth/pipeline/detect/detect.h"

namespace headbooth::pipeline::detect::internal {

/// Skin-tone mask (Kán §3.2, Fig. 6): a pixel is skin when its (Cr, Cb) lies in the skin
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

/// Classic (Kán) front detector: Haar face + eyes, CrCb skin, geometric priors for nose and
/// mouth. `box` restricts the search when given (non-empty). Fills landmarks as documented on
/// FrontDetection.
Result<FrontDetection> classicFront(const cv::Mat& bgr, const cv::Mat& grey,
                                    const DetectParams& params, std::vector<Warning>& warnings);

/// cv::grabCut initialised from `mask` (GC_INIT_WITH_MASK), `iterations` rounds. GrabCut seeds its
/// colour models' k-means from the thread's RNG; that RNG is reset first, so a photograph gives
/// the same outline whatever ran on this thread before it (gallery and batch workers run many).
void seededGrabCut(const cv::Mat& image, cv::Mat& mask, int iterations);

/// Full-resolution boundary refinement of a GrabCut mask computed on `small` (a region of
/// `roiSize` pixels downscaled by `s`): in the band where `fgSmall` is uncertain, a pixel far
/// from the local backdrop statistics is head (silhouette.cpp). `fullRes(rect)` gives the region's
/// full-resolution image inside `rect` (region coordinates), in the same 3-channel 8-bit features
/// as `small`; it is asked once, for the band's bounding box. With `halfWay` > 0, where the
/// head next to the outline differs clearly from the backdrop, a pixel must also lie that share
/// of the way from the backdrop to the head's colour there. Returns the roiSize mask.
cv::Mat refineBoundary(const std::function<cv::Mat(const cv::Rect&)>& fullRes, cv::Size roiSize,
                       const cv::Mat& small, const cv::Mat& fgSmall, double s,
                       float halfWay = 0.f);

/// True when the face outline (jaw 0–16), the brows (17–26) and the nasion (27) were found, as
/// the dlib detector finds them; the classic detector does not.
bool hasFaceOutline(const FrontDetection& f);
/// Where the front head (hair included) may be: ±1.7 face heights (27 → 8) beside the jaw's
/// centre, from 2.8 above the chin to 0.9 below, clipped to the image.
cv::Rect frontHeadRegion(const FrontDetection& f, cv::Size size);
/// Front head + hair + neck mask (full image size, 0/255) without a background plate
/// (silhouette_front.cpp). Needs hasFaceOutline(f). The shoulders are not cut yet.
cv::Mat frontHeadMask(const cv::Mat& bgr, const FrontDetection& f);

/// Front landmark refinements (front_refine.cpp; docs/detection.md "Front landmarks"), in
/// full-resolution pixels: the cheek points 1–3 / 13–15 moved to the cheek's outline; the eye
/// corners and lids moved onto the white of the eye; the template offsets.
void refineCheeks(const cv::Mat& grey, std::array<cv::Point2f, 68>& pts);
void refineEyes(const cv::Mat& bgr, std::array<cv::Point2f, 68>& pts);
void applyTemplateOffsets(std::array<cv::Point2f, 68>& pts);

/// Open eyes of a dlib detection (0–2): per eye, OpenCV's open-eye Haar cascade (or its
/// eyeglasses variant, haarDir) run on the eye's window (brow to cheek, twice the corner
/// distance wide, scaled to a 40 px eye). Viola–Jones eye cascades are trained on open eyes and
/// do not fire on a shut lid. −1 when the cascades cannot be loaded.
int openEyeCount(const cv::Mat& grey, const FrontDetection& det, const std::string& haarDir);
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

/// Shape measures of a facial contour given in the face frame (x anterior, y down; see
/// profile_contour.cpp). contourTurn: the signed turn at i over ±k points (radians, positive
/// turning towards posterior while walking down). hullDepth: per point of [i0, i1], its distance
/// inside the convex hull of that stretch (0 on the hull and outside the stretch).
/// contourBulge: the point of [i0, i1] farthest in front of the chord i0 → i1 (-1 if empty).
double contourTurn(const std::vector<Eigen::Vector2d>& q, int i, int k);
std::vector<double> hullDepth(const std::vector<Eigen::Vector2d>& q, int i0, int i1);
int contourBulge(const std::vector<Eigen::Vector2d>& q, int i0, int i1);

/// Loads the Haar cascades of `dir` now. Errors: ModelMissing (message names the path).
Result<void> preloadHaar(const std::string& dir);

}  // namespace headbooth::pipeline::detect::internal
