#pragma once
// Feature detection on the front and profile photographs (docs/architecture.md §5.1, Kán §3.2).
//
// Frames and units: every position is in image pixels of the view it belongs to, origin
// top-left, x right, y down, integer coordinates at pixel centres (OpenCV/dlib convention, as in
// fixture.json). Sizes are pixels. Angles are degrees.
//
// Entry points, in the order the pipeline calls them:
//   detectFront()        face box + 68 iBUG landmarks (dlib, or Kán's classic detector)
//   segmentHead()        binary head+neck silhouette of one view and its outer contour
//   analyseProfile()     Kán Fig. 8: probes, bounding box, facial/back contour, landmarks
//   detect()             all of the above for a front + profile pair, with input checks
// Failures are typed errors (`Error::code`, see kErrorCodes below); conditions that still allow a
// usable result are Warnings in the result.

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view.h"
#include "headbooth/result.h"

namespace headbooth::config {
struct PipelineConfig;
}

namespace headbooth::pipeline::detect {

using core::Image8;
using core::ProfileSide;

/// Front landmark detector. Auto tries dlib and falls back to classic when dlib finds no face
/// (or its model cannot be loaded); the detector actually used is recorded in the result.
enum class FrontDetector { Dlib, Classic, Auto };
/// How a silhouette was obtained (plate: background-plate difference; grabcut: GrabCut seeded by
/// face box, skin and image border; skin: YCrCb skin tone + median filter, Kán Fig. 8 — the
/// skin fallback does not include hair).
enum class SilhouetteMethod { Plate, GrabCut, Skin };

const char* toString(FrontDetector d);
const char* toString(SilhouetteMethod m);
std::optional<FrontDetector> frontDetectorFromString(const std::string& s);
std::optional<ProfileSide> profileSideFromString(const std::string& s);

/// Stable error codes returned by this module (Error::code):
///   "NoFace"        no face found in the front image
///   "AmbiguousFace" two or more faces of about the same size and centrality
///   "FaceCut"       the face box (or head silhouette) touches the image border
///   "WrongProfileSide" the profile's nose points the other way than pipeline.profile_side
///   "NoHead"        no head silhouette could be separated from the background
///   "UniformImage"  the image is empty, blank or has (almost) no contrast
///   "ImageTooSmall" below DetectParams::minImageSide pixels on a side
///   "PlateMismatch" a background plate of a different size than its photo
///   "ModelMissing"  the dlib model or a Haar cascade file cannot be loaded
/// plus core::readImage's "NotFound", "CorruptImage", "TooLarge", "Unreadable" for files.
/// Warning codes: "SeveralFaces", "FaceTurned", "EyesClosed", "DlibFallback", "ClassicApprox",
/// "SkinSilhouette", "NoTragus", "LowConfidence".
struct Warning {
    Errc code = Errc::Internal;
    std::string message;
};

/// Axis-aligned box in pixels.
struct Box {
    int x = 0, y = 0, width = 0, height = 0;
    bool empty() const { return width <= 0 || height <= 0; }
    Eigen::Vector2d centre() const { return {x + 0.5 * (width - 1), y + 0.5 * (height - 1)}; }
};

/// A detected point with a confidence in [0, 1] (0: not detected — the position is meaningless).
struct Landmark {
    Eigen::Vector2d position = Eigen::Vector2d::Zero();
    double confidence = 0.0;
    bool found() const { return confidence > 0.0; }
};

/// Build-time model locations (cmake HEADBOOTH_DLIB_MODEL, HEADBOOTH_HAAR_DIR; Debian
/// libdlib-data and opencv-data), the defaults of DetectParams::shapePredictor / haarDir.
std::string defaultShapePredictor();
std::string defaultHaarDir();

/// Parameters of the whole stage. Defaults are the values measured on the synthetic fixtures
/// (docs/detection.md); config key `pipeline.detect` maps onto this struct.
struct DetectParams {
    FrontDetector detector = FrontDetector::Auto;
    ProfileSide profileSide = ProfileSide::Left;  ///< which side the profile camera sees
    /// dlib 68-landmark shape predictor (config pipeline.detect.shape_predictor) and the
    /// directory of OpenCV's Haar cascades (pipeline.detect.haar_dir). Each file is loaded once
    /// per process; a missing one is "ModelMissing" naming the path (auto: DlibFallback).
    std::string shapePredictor = defaultShapePredictor();
    std::string haarDir = defaultHaarDir();
    /// Images smaller than this on either side are refused ("ImageTooSmall"): dlib's HOG window
    /// is 80 px and the face must be several times that for 2% landmark accuracy.
    int minImageSide = 200;
    /// Width of the downscaled copy the face detectors scan (HOG, Haar). The box is then scaled
    /// back; landmarks always use full resolution. A second pass at twice this width runs when
    /// the first finds nothing.
    int detectWidth = 400;
    /// Second face counts as "equal" (error AmbiguousFace) when its area × centrality is within
    /// this ratio of the largest; otherwise the best is taken with a SeveralFaces warning.
    double ambiguousFaceRatio = 0.8;
    /// Warn (FaceTurned) above this estimated absolute yaw. Measured on the real development
    /// photographs (docs/detection.md "visitor checks"): faces looking at the camera reach 25°
    /// with this estimator (straight and tilted cameras); the synthetic head turned by 35° is
    /// estimated above 30°.
    double maxYawDeg = 28.0;
    /// dlib only: warn (EyesClosed) when OpenCV's open-eye Haar cascade (haarcascade_eye.xml, or
    /// the eyeglasses variant) finds no eye in the window of either eye (docs/detection.md
    /// "visitor checks"). Off: no EyesClosed check.
    bool checkEyesOpen = true;
    /// dlib only: move the eye corners and lids onto the white of the eye (docs/detection.md
    /// "eye outline"); off = dlib's eye points as the predictor gives them.
    bool refineEyes = true;
    /// Move the points that this detector places systematically off the template's landmark
    /// vertices by the mean offset measured on synthetic fixtures (front, dlib only: 42 inner
    /// points; the profile points have no offsets). The fit
    /// pins the template's vertices onto the points, so a placement habit slides the surface
    /// under the photographs (docs/detection.md "template offsets"). Off = the detector's
    /// placement.
    bool templateOffsets = true;
    /// A face box within this many pixels of the border counts as cut ("FaceCut").
    int borderMarginPx = 2;
    /// Images whose grey standard deviation is below this are "UniformImage".
    double minContrast = 4.0;

    // --- silhouette ---
    /// Background-plate difference threshold on the max channel difference (0..255), after a
    /// 5×5 blur of both images.
    int plateThreshold = 28;
    /// GrabCut runs on a copy of the head region whose longer side is this many pixels, for
    /// this many iterations; the boundary is then refined at full resolution in the band of
    /// about ±3 downscaled pixels where the coarse mask is uncertain.
    int grabCutSide = 150;
    int grabCutIterations = 2;
    /// Neck line: at most this many face heights (front: landmark 27 to 8) below the chin, and
    /// higher where the silhouette widens into shoulders (width above shoulderWidthRatio × the
    /// narrowest neck width below the jaw).
    double maxNeckBelowChin = 0.9;
    double shoulderWidthRatio = 1.35;
    /// Median filter aperture of the skin mask (Kán Fig. 8), odd; scaled with image size.
    int medianAperture = 5;

    // --- profile ---
    int probeCount = 72;  ///< moving probes from the head centre (Kán Fig. 8)
    /// Gaussian smoothing (along the contour) of the facial and back contours, in pixels per
    /// 1000 px of expected head height.
    double contourSmoothSigma = 4.0;
    /// Menton: the chin's extreme in the direction this many degrees from "down" towards
    /// anterior (0: simply the lowest point before the throat).
    double mentonTiltDeg = 15.0;
};

/// The configuration's [pipeline] as detection parameters: pipeline.detect's detector and model
/// files, and pipeline.profile_side (a capture that names its side overrides it).
DetectParams paramsFromConfig(const config::PipelineConfig& config);

/// Front-view result. `landmarks` holds all 68 iBUG points for dlib; the classic detector fills
/// only the eyes (36–47, from the Haar eye boxes), the nose tip (30), nostrils/subnasale
/// (31–35, 33) and the mouth corners and centre (48, 54, 51, 57, 62, 66); the others have
/// confidence 0.
struct FrontDetection {
    std::string detector;  ///< "dlib" or "classic"
    Box faceBox;
    double faceConfidence = 0.0;
    std::array<Landmark, 68> landmarks{};
    double yawDeg = 0.0;     ///< estimated head yaw, + = subject turned to their left
    double eyeAspect = 0.0;  ///< mean eye aspect ratio (0 when eyes not found)
    /// Eyes (0–2) in which the open-eye cascade found an eye; −1 when not checked (classic
    /// detector, checkEyesOpen off, or the cascade could not be loaded).
    int openEyes = -1;
    double faceHeightPx = 0.0;  ///< landmark 27 to landmark 8 (classic: estimated)
    int facesFound = 0;
    /// Mean of eye landmarks 36–41 (subject's right eye, image left) and 42–47.
    Eigen::Vector2d eyeCentre(bool subjectRight) const;
};

struct Silhouette {
    SilhouetteMethod method = SilhouetteMethod::GrabCut;
    Image8 mask;  ///< 1 channel, 255 = head (hair, ears, neck down to the neck line)
    std::vector<Eigen::Vector2i> contour;  ///< outer contour, pixel centres, image order
    Box box;
    int neckLineY = -1;  ///< rows below this were cut away as shoulders/torso (-1: none cut)
    double confidence = 0.0;
};

/// Kán Fig. 8 profile analysis. Named landmarks use docs/architecture.md §12.4 names: the midline points
/// from the facial contour, opisthocranion from the back contour, and the tragus ("tragus_left"
/// or "tragus_right", the side the camera sees) from the concha inside the outline (absent,
/// with a NoTragus warning, when no ear hollow is visible).
struct ProfileDetection {
    ProfileSide side = ProfileSide::Left;  ///< verified from the image
    Eigen::Vector2d headCentre = Eigen::Vector2d::Zero();
    std::vector<Eigen::Vector2d> probeEnds;      ///< where each moving probe left the head
    Box headBox;                                 ///< bounding box of the probe ends
    std::vector<Eigen::Vector2d> facialContour;  ///< smoothed, from vertex down to the neck
    std::vector<Eigen::Vector2d> backContour;    ///< smoothed, from vertex down the back
    std::map<std::string, Landmark> landmarks;
    double headHeightPx = 0.0;  ///< vertex to menton
};

struct DetectionResult {
    FrontDetection front;
    Silhouette frontSilhouette;
    ProfileDetection profile;
    Silhouette profileSilhouette;
    std::vector<Warning> warnings;
};

/// Front face box + landmarks. `warnings` receives SeveralFaces / FaceTurned / EyesClosed /
/// DlibFallback. Errors: NoFace, AmbiguousFace, FaceCut, UniformImage, ImageTooSmall,
/// ModelMissing.
Result<FrontDetection> detectFront(const Image8& rgb, const DetectParams& params,
                                   std::vector<Warning>& warnings);

/// What segmentHead knows about the subject before segmenting.
struct SegmentHints {
    std::string viewName = "front";        ///< used in messages ("front camera: ...")
    const Image8* plate = nullptr;         ///< empty-booth background plate of the same camera
    const FrontDetection* face = nullptr;  ///< front only: seeds GrabCut and the neck line
    /// When the head is cut by the border (FaceCut), receives the silhouette that touches it
    /// (for the overlays: they show where it runs into the border).
    Silhouette* rejected = nullptr;
};

/// Head + neck silhouette of one view: plate difference when a plate is given, else GrabCut
/// seeded from the face box (front) or the skin region (profile), skin mask and image border,
/// else skin tone + median filter. Shoulders, clothing and hands below the neck line are cut.
Result<Silhouette> segmentHead(const Image8& rgb, const SegmentHints& hints,
                               const DetectParams& params, std::vector<Warning>& warnings);

/// Kán Fig. 8 on a profile silhouette: median filter, head centre, moving probes, bounding
/// box; the facial contour (face side) and back contour, smoothed; landmarks from extrema and
/// curvature. Verifies the nose points the way `params.profileSide` says (WrongProfileSide).
Result<ProfileDetection> analyseProfile(const Image8& rgb, const Silhouette& silhouette,
                                        const DetectParams& params, std::vector<Warning>& warnings);

/// Inputs of a full detection run.
struct DetectInput {
    const Image8* front = nullptr;
    const Image8* profile = nullptr;
    const Image8* frontPlate = nullptr;    ///< optional
    const Image8* profilePlate = nullptr;  ///< optional
};

/// Front + profile detection with all input checks. Error messages start with the camera
/// ("front camera: ...", "profile camera: ...").
/// On failure `partial`, when given, receives what was found before the failure, for the
/// overlays: the front detection and the silhouettes and profile analysis that succeeded, a
/// silhouette refused as cut by the border (FaceCut) as it was found (the others keep their
/// defaults: empty box, no landmarks, empty mask) and the warnings so far.
Result<DetectionResult> detect(const DetectInput& input, const DetectParams& params,
                               DetectionResult* partial = nullptr);

/// JSON form used in detect.json and report.json ("detection"): boxes, landmarks with
/// confidences (front as 68-entry array, null where not found; profile by name), detector and
/// silhouette method, yaw, contour lengths, warnings. Masks are not embedded.
nlohmann::json toJson(const DetectionResult& result);
nlohmann::json toJson(const FrontDetection& front);
nlohmann::json toJson(const ProfileDetection& profile);
nlohmann::json toJson(const Silhouette& silhouette);
nlohmann::json toJson(const Warning& warning);

/// Overlay PNGs for a person to check: silhouette tinted and outlined, boxes, landmarks. Parts
/// that were not found (empty box or mask, no landmarks) are left out.
Image8 drawFrontOverlay(const Image8& rgb, const FrontDetection& front, const Silhouette& sil);
Image8 drawProfileOverlay(const Image8& rgb, const ProfileDetection& profile,
                          const Silhouette& sil);

/// Both overlays of a pair, each with a caption band above the photo that says the outcome in
/// words: the refusal (`error`: code and message, on red) when set, else the warnings (on
/// amber), else "detected" (on green). With an error, `result` holds what was found before the
/// failure (detect()'s `partial`); the photos may be empty (not decoded): that overlay is then
/// the caption alone.
struct Overlays {
    Image8 front, profile;
};
Overlays drawOverlays(const Image8& front, const Image8& profile, const DetectionResult& result,
                      const Error* error, const std::vector<Warning>& warnings);

/// Loads the dlib model and Haar cascades that `params` names now (they are otherwise loaded on
/// first use, once per process and path). Errors: ModelMissing, naming the missing path; with
/// the auto detector a missing dlib model is not an error (each photo then falls back to
/// classic with a DlibFallback warning).
Result<void> preloadModels(const DetectParams& params);
/// The same with the build-time model locations.
Result<void> preloadModels(FrontDetector detector);

}  // namespace headbooth::pipeline::detect
