// Bad input that needs a real face, built from fixture photographs: several faces, two equal
// faces, a face cut by the border, closed eyes, a turned head, a profile facing the wrong way.
// Each asserts the error or warning code and the operator's message.
#include <algorithm>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "fixture_util.h"
#include "headbooth/pipeline/core/image_cv.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/synth/render.h"

namespace {

using namespace detect_test;
using namespace headbooth::pipeline;
using ::testing::HasSubstr;

bool hasWarning(const std::vector<detect::Warning>& w, const std::string& code,
                std::string* message = nullptr) {
    for (const auto& x : w)
        if (x.code == code) {
            if (message) *message = x.message;
            return true;
        }
    return false;
}

cv::Scalar backdropColour(const cv::Mat& bgr) {
    return cv::mean(bgr(cv::Rect(0, 0, bgr.cols / 10, bgr.rows / 10)));
}

TEST(DetectFaceInput, SeveralFacesTakesLargestWithWarning) {
    const Fixture& f = fixture(1, "ortho");
    const cv::Mat a = core::toMat(f.front);
    cv::Mat canvas(a.rows, a.cols * 2, CV_8UC3, backdropColour(a));
    a.copyTo(canvas(cv::Rect(a.cols / 2, 0, a.cols, a.rows)));
    cv::Mat small;
    cv::resize(a, small, cv::Size(), 0.6, 0.6, cv::INTER_AREA);
    small.copyTo(
        canvas(cv::Rect(canvas.cols - small.cols - 4, a.rows / 4, small.cols, small.rows)));
    std::vector<detect::Warning> w;
    detect::DetectParams p = paramsFor(f);
    p.detectWidth = canvas.cols;  // scan at full size so that the small face is big enough for HOG
    auto r = detect::detectFront(core::fromMat8(canvas), p, w);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->facesFound, 2);
    EXPECT_NEAR(r->faceBox.centre().x(),
                a.cols / 2 + f.meta["landmarks"]["front"][30][0].get<double>(),
                0.2 * r->faceBox.width);
    std::string msg;
    ASSERT_TRUE(hasWarning(w, "SeveralFaces", &msg));
    EXPECT_THAT(msg, HasSubstr("front camera: 2 faces found; using the largest, most central one"));
}

TEST(DetectFaceInput, TwoEqualFacesIsAnError) {
    const Fixture& f = fixture(1, "ortho");
    const cv::Mat a = core::toMat(f.front);
    cv::Mat canvas;
    cv::hconcat(a, a, canvas);
    for (auto det : {detect::FrontDetector::Dlib, detect::FrontDetector::Classic}) {
        detect::DetectParams p = paramsFor(f);
        p.detector = det;
        std::vector<detect::Warning> w;
        auto r = detect::detectFront(core::fromMat8(canvas), p, w);
        ASSERT_FALSE(r.ok()) << detect::toString(det);
        EXPECT_EQ(r.error().code, "AmbiguousFace") << detect::toString(det);
        EXPECT_THAT(r.error().message, HasSubstr("front camera: 2 faces of similar size found"));
    }
}

TEST(DetectFaceInput, FaceCutByBorder) {
    const Fixture& f = fixture(1, "ortho");
    const cv::Mat a = core::toMat(f.front);
    // Crop so that the image's left edge runs through the subject's right cheek.
    const int x0 = cvRound(f.meta["landmarks"]["front"][36][0].get<double>());
    const cv::Mat cut = a(cv::Rect(x0, 0, a.cols - x0, a.rows)).clone();
    std::vector<detect::Warning> w;
    auto r = detect::detectFront(core::fromMat8(cut), paramsFor(f), w);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, "FaceCut");
    EXPECT_THAT(r.error().message, HasSubstr("front camera: the "));
    EXPECT_THAT(r.error().message, HasSubstr("the subject should move to the centre of the frame"));
}

TEST(DetectFaceInput, EyesClosedWarns) {
    const Fixture& f = fixture(1, "ortho");
    cv::Mat a = core::toMat(f.front).clone();
    const auto& gt = f.meta["landmarks"]["front"];
    // Paint each eye over with skin from just below it and draw the closed lid's lash line.
    for (int first : {36, 42}) {
        std::vector<cv::Point> eye;
        for (int i = first; i < first + 6; ++i)
            eye.emplace_back(cvRound(gt[i][0].get<double>()), cvRound(gt[i][1].get<double>()));
        const cv::Rect box = cv::boundingRect(eye);
        const int pad = box.height;
        const cv::Rect region(box.x - pad, box.y - pad / 2, box.width + 2 * pad, box.height + pad);
        const cv::Scalar skin = cv::mean(a(cv::Rect(box.x, box.br().y + pad, box.width, pad)));
        cv::ellipse(a,
                    cv::RotatedRect(cv::Point2f(box.x + box.width / 2.f, box.y + box.height / 2.f),
                                    cv::Size2f(region.width, region.height), 0),
                    skin, cv::FILLED, cv::LINE_AA);
        cv::line(a, eye[0], eye[3], cv::Scalar(40, 40, 50), std::max(1, box.height / 6),
                 cv::LINE_AA);
    }
    std::vector<detect::Warning> w;
    auto r = detect::detectFront(core::fromMat8(a), paramsFor(f), w);
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::string msg;
    ASSERT_TRUE(hasWarning(w, "EyesClosed", &msg))
        << "eye aspect " << r->eyeAspect << ", eye contrast " << r->eyeContrast;
    EXPECT_THAT(msg, HasSubstr("front camera: the eyes look closed"));
    // The untouched photo gives no such warning.
    std::vector<detect::Warning> w0;
    ASSERT_TRUE(detect::detectFront(f.front, paramsFor(f), w0).ok());
    EXPECT_FALSE(hasWarning(w0, "EyesClosed"));
    EXPECT_FALSE(hasWarning(w0, "FaceTurned"));
}

// Renders the fixture's ground-truth head turned by `yawDeg` about the vertical axis.
core::Image8 renderTurned(const Fixture& f, double yawDeg) {
    auto model = exporter::readGlb((f.dir / "gt/mesh.glb").string());
    EXPECT_TRUE(model.ok());
    auto tex = core::readImage((f.dir / "gt/texture.png").string());
    EXPECT_TRUE(tex.ok());
    core::View v = core::viewFromJson(f.meta["views"]["front"]).value();
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(yawDeg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
    // Rotating the camera about the head's vertical axis by −yaw is the head turned by +yaw.
    const Eigen::Vector3d centre = v.R.transpose() * (Eigen::Vector3d(0, 0, 0) - v.t);
    (void)centre;
    v.R = v.R * turn;
    synth::RenderLayers layers = synth::renderLayers(model->mesh, *tex, v, 1000.0);
    synth::LightSetup light;
    light.flash = {0.75f, 0.75f, 0.75f};
    light.ambient = {0.25f, 0.25f, 0.25f};
    return synth::expose(synth::compose(layers, synth::Backdrop{}, light), synth::SensorNoise{}, 7);
}

TEST(DetectFaceInput, TurnedFaceWarnsWithYaw) {
    const Fixture& f = fixture(1, "ortho");
    const core::Image8 img = renderTurned(f, 35.0);
    std::vector<detect::Warning> w;
    auto r = detect::detectFront(img, paramsFor(f), w);
    ASSERT_TRUE(r.ok()) << r.error().message;
    std::string msg;
    ASSERT_TRUE(hasWarning(w, "FaceTurned", &msg)) << "yaw " << r->yawDeg;
    EXPECT_GT(std::abs(r->yawDeg), 20.0);
    EXPECT_THAT(msg, HasSubstr("front camera: the face is turned about "));
    EXPECT_THAT(msg, HasSubstr("ask the subject to look straight into the front camera"));
}

TEST(DetectFaceInput, ProfileFacingTheWrongWay) {
    const Fixture& f = fixture(1, "ortho");
    cv::Mat flipped;
    cv::flip(core::toMat(f.profile), flipped, 1);
    const core::Image8 img = core::fromMat8(flipped);
    detect::DetectParams p = paramsFor(f);
    ASSERT_EQ(p.profileSide, core::ProfileSide::Left) << "fixture default profile side";
    detect::DetectInput in;
    in.front = &f.front;
    in.profile = &img;
    auto r = detect::detect(in, p);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().code, "WrongProfileSide");
    EXPECT_THAT(r.error().message,
                HasSubstr("profile camera: the nose points right but pipeline.profile_side = left"));
}

}  // namespace
