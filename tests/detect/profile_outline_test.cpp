// Profile analysis (profile.cpp) on drawn head outlines: the outline shapes of real profile
// photographs that misled the side decision and the nose (docs/detection.md "Real photographs
// (profile view)"), reproduced without the photographs so that CI guards them. A left profile
// (nose towards image-left) is drawn as a polygon; the right profile is its mirror image.
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/detect/detect.h"

using headbooth::Errc;

namespace {

using namespace headbooth::pipeline;

constexpr int kSize = 800;
const cv::Point kNoseTip(220, 390);

// Vertex, back of the skull, nape, neck, throat, chin, lips, nose, forehead (left profile).
const std::vector<cv::Point> kHead = {
    {420, 110}, {530, 140}, {590, 220}, {600, 320}, {580, 420}, {540, 480}, {520, 560},
    {520, 799}, {360, 799}, {360, 600}, {300, 560}, {280, 540}, {270, 510}, {268, 480},
    {275, 465}, {268, 450}, {278, 420}, kNoseTip,   {268, 300}, {262, 270}, {270, 200},
    {330, 140}};
// A quiff: hair standing out over the forehead, farther forward than the nose, down to the
// brow (as 026's in the development set).
const std::vector<cv::Point> kQuiff = {{320, 130}, {200, 160}, {185, 230}, {200, 275}, {262, 280}};

struct Drawn {
    core::Image8 rgb;
    detect::Silhouette silhouette;
};

Drawn draw(const std::vector<std::vector<cv::Point>>& polys, bool mirror) {
    cv::Mat m = cv::Mat::zeros(kSize, kSize, CV_8UC1);
    cv::fillPoly(m, polys, cv::Scalar(255));
    if (mirror) cv::flip(m, m, 1);
    Drawn d;
    d.silhouette.mask = core::fromMat8(m);
    const cv::Rect bb = cv::boundingRect(m);
    d.silhouette.box = detect::Box{bb.x, bb.y, bb.width, bb.height};
    d.silhouette.confidence = 0.85;
    d.rgb = core::Image8(kSize, kSize, 3, 90);  // no ear to find: the tragus is not asked for
    return d;
}

headbooth::Result<detect::ProfileDetection> analyse(const Drawn& d, core::ProfileSide side) {
    detect::DetectParams p;
    p.profileSide = side;
    std::vector<detect::Warning> w;
    return detect::analyseProfile(d.rgb, d.silhouette, p, w);
}

TEST(ProfileOutline, PlainHeadFindsTheNoseOnEitherSide) {
    for (bool mirror : {false, true}) {
        const Drawn d = draw({kHead}, mirror);
        const auto side = mirror ? core::ProfileSide::Right : core::ProfileSide::Left;
        const auto r = analyse(d, side);
        ASSERT_TRUE(r) << r.error().message;
        const auto& prn = r->landmarks.at("pronasale").position;
        const double tipX = mirror ? kSize - 1 - kNoseTip.x : kNoseTip.x;
        EXPECT_NEAR(prn.x(), tipX, 4);
        EXPECT_NEAR(prn.y(), kNoseTip.y, 6);
    }
}

// The quiff is the most anterior part of the middle of the head: the nose is where the outline
// stands out from its neighbours, not the outline's most anterior point there.
TEST(ProfileOutline, QuiffOverTheForeheadIsNotTheNose) {
    for (bool mirror : {false, true}) {
        const Drawn d = draw({kHead, kQuiff}, mirror);
        const auto side = mirror ? core::ProfileSide::Right : core::ProfileSide::Left;
        const auto r = analyse(d, side);
        ASSERT_TRUE(r) << (mirror ? "mirrored: " : "") << r.error().message;
        EXPECT_EQ(r->side, side);
        const auto& prn = r->landmarks.at("pronasale").position;
        const double tipX = mirror ? kSize - 1 - kNoseTip.x : kNoseTip.x;
        EXPECT_NEAR(prn.x(), tipX, 4);
        EXPECT_NEAR(prn.y(), kNoseTip.y, 6);
        // The side set the wrong way is refused, naming the key.
        const auto wrong = analyse(d, mirror ? core::ProfileSide::Left : core::ProfileSide::Right);
        ASSERT_FALSE(wrong);
        EXPECT_EQ(wrong.error().code, Errc::WrongProfileSide) << wrong.error().message;
        EXPECT_NE(wrong.error().message.find("pipeline.profile_side"), std::string::npos);
    }
}

// A fringe of hair over the forehead meets the skin in a notch 0.3 head heights above the nose
// tip, deeper behind the fringe and the nose than the shallow nasion below it (021 left, 022
// left, 025 left and right, 026 right, 028 right, 034 left and 038 right in the development
// set): the nasion is the deepest point where a nasion lies, not the deepest point between
// the hair and the nose.
TEST(ProfileOutline, NotchUnderAFringeIsNotTheNasion) {
    std::vector<cv::Point> head = kHead;
    const cv::Point nasion(255, 305);
    for (auto& p : head)
        if (p == cv::Point(268, 300)) p = nasion;  // a shallow nasion
    // The fringe: hair swept forward from the crown, ending on the forehead at y ≈ 250.
    const std::vector<cv::Point> fringe = {{330, 140}, {250, 170}, {212, 215}, {225, 240},
                                           {266, 252}, {268, 230}};
    for (bool mirror : {false, true}) {
        const Drawn d = draw({head, fringe}, mirror);
        const auto side = mirror ? core::ProfileSide::Right : core::ProfileSide::Left;
        const auto r = analyse(d, side);
        ASSERT_TRUE(r) << (mirror ? "mirrored: " : "") << r.error().message;
        ASSERT_TRUE(r->landmarks.count("nasion"));
        const auto& n = r->landmarks.at("nasion").position;
        const double x = mirror ? kSize - 1 - nasion.x : nasion.x;
        EXPECT_NEAR(n.x(), x, 6) << (mirror ? "mirrored" : "");
        EXPECT_NEAR(n.y(), nasion.y, 12) << (mirror ? "mirrored" : "");
    }
}

}  // namespace
