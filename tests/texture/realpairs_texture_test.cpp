// The texture of real heads (the development photographs of tests/data/realpairs, read from
// HEADBOOTH_REALPAIRS; skipped without them), on every straight pair that `headbooth process`
// finishes: the photo pixels read outside the reference masks drawn by eye (front masks;
// profile masks when their files are present) and the blank-filled fraction. The targets
// (docs/texture.md: nothing read outside the masks; blank ≤ 15 % of the covered texels per pair,
// median ≤ 10 %) are not reached: the pixels read outside are the detected silhouettes' own
// error against the references, and the blank texels are where neither photograph sees the head
// (the neck below the frame, under the chin, the crown and the back). The test asserts the
// figures reached, so that a regression fails, and that every head over 15 % says so in its
// report. The synthetic fixtures guard the same failure modes in CI (synth_test.cpp).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/pipeline.h"
#include "headbooth_test/paths.h"

using namespace headbooth::pipeline;
namespace fs = std::filesystem;

namespace {

// The reference mask of one photograph (tests/data/realpairs/masks/NNN_<image>.json) as a
// 0/255 image, and the first row below the compared part (the image height: all rows).
struct Reference {
    bool found = false;
    cv::Mat mask;
    int endRow = 0;
};

Reference referenceMask(const std::string& subject, const std::string& image, int w, int h) {
    Reference r;
    const fs::path dir = headbooth::test::sourceDir() / "tests/data/realpairs";
    std::ifstream f(dir / "masks" / (subject + "_" + image + ".json"));
    if (!f) return r;
    const nlohmann::json j = nlohmann::json::parse(f);
    r.found = true;
    r.mask = cv::Mat::zeros(h, w, CV_8UC1);
    for (const auto& poly : j["polygons"]) {
        std::vector<cv::Point> pts;
        for (const auto& p : poly) pts.emplace_back(p[0].get<int>(), p[1].get<int>());
        cv::fillPoly(r.mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255));
    }
    r.endRow = h;
    if (j.contains("neck_line_y")) {
        r.endRow = std::min(h, j["neck_line_y"].get<int>());
    } else {
        // Profiles: compared above menton + 0.25 × (vertex–menton), as the detection tests do.
        std::ifstream lf(dir / "landmarks" / (subject + "_" + image + ".json"));
        if (lf) {
            const nlohmann::json l = nlohmann::json::parse(lf)["points"];
            if (l.contains("menton") && l.contains("vertex")) {
                const double m = l["menton"][1].get<double>(), v = l["vertex"][1].get<double>();
                r.endRow = std::min(h, static_cast<int>(m + 0.25 * (m - v)));
            }
        }
    }
    return r;
}

// Of the pixels the texture read above the reference's compared rows' end, the fraction outside
// the reference mask.
double outsideReference(const core::Image8& sampled, const Reference& ref) {
    long read = 0, outside = 0;
    for (int y = 0; y < std::min(sampled.height, ref.endRow); ++y)
        for (int x = 0; x < sampled.width; ++x)
            if (sampled.at(x, y, 0)) {
                ++read;
                outside += !ref.mask.at<std::uint8_t>(y, x);
            }
    EXPECT_GT(read, 0) << "the texture read no photo pixel above the compared rows";
    return read ? double(outside) / read : 0.0;
}

// The figures reached (see the header comment).
// Of a view's pixels read, outside its reference mask: the front's silhouettes keep less
// clothing than the profile's (docs/texture.md).
constexpr double kFrontOutsideReached = 0.07;
constexpr double kProfileOutsideReached = 0.14;
constexpr double kBlankReached = 0.35;    // per pair
constexpr double kBlankMedianReached = 0.23;
// The blank inside the photographs' frames (blank_fraction − blank_beyond_frame_fraction): what
// a camera framed but the texture could not use (crown, back of the head, under the chin).
constexpr double kInFrameBlankReached = 0.22;  // per pair
constexpr double kInFrameBlankMedianReached = 0.15;

const core::Image8* debugImage(const RunOutput& out, const std::string& stem) {
    for (const auto& [name, image] : out.textureDebug)
        if (name == stem) return &image;
    return nullptr;
}

}  // namespace

TEST(RealTexture, SamplesInsideReferenceMasksAndBlankFilling) {
    const char* env = std::getenv("HEADBOOTH_REALPAIRS");
    const std::string root = env ? env : "";
    if (root.empty())
        GTEST_SKIP() << "HEADBOOTH_REALPAIRS not set: the real development photographs are not "
                        "available (tests/data/realpairs/README.md)";
    const auto loaded = headbooth::config::load(fs::path{});
    auto pipe = Pipeline::create(loaded.config.pipeline);
    ASSERT_TRUE(pipe.ok()) << pipe.error().message;
    std::vector<double> blanks, inFrame;
    int processed = 0, failed = 0;
    for (int s = 21; s <= 39; ++s) {  // 001–020 are held out and never read
        char subject[8];
        std::snprintf(subject, sizeof subject, "%03d", s);
        for (const std::string side : {"left", "right"}) {
            const fs::path dir = fs::path(root) / subject;
            PipelineInputs in;
            in.front = (dir / "front.jpg").string();
            in.profile = (dir / (side + ".jpg")).string();
            in.profileSide = side == "left" ? core::ProfileSide::Left : core::ProfileSide::Right;
            RunOptions ro;
            ro.textureDebug = true;
            const RunOutput out = (*pipe)->run(in, ro);
            if (!out.ok) {
                ++failed;
                std::printf("%s/front+%s: not processed (%s)\n", subject, side.c_str(),
                            out.error ? headbooth::errcName(out.error->code).c_str() : "?");
                continue;
            }
            ++processed;
            const double blank = out.report["metrics"]["blank_fraction"].get<double>();
            blanks.push_back(blank);
            const double beyond =
                out.report["metrics"]["blank_beyond_frame_fraction"].get<double>();
            EXPECT_LE(beyond, blank) << subject << "/front+" << side;
            inFrame.push_back(blank - beyond);
            EXPECT_LE(blank - beyond, kInFrameBlankReached) << subject << "/front+" << side;
            std::string line;
            for (const auto& [view, image] :
                 {std::pair<std::string, std::string>{"front", "front"}, {"profile", side}}) {
                const core::Image8* sampled = debugImage(out, "sampled_" + view);
                ASSERT_NE(sampled, nullptr) << view;
                const Reference ref =
                    referenceMask(subject, image, sampled->width, sampled->height);
                if (!ref.found) {
                    line += "  " + view + ": no reference mask";
                    continue;
                }
                const double outside = outsideReference(*sampled, ref);
                char text[64];
                std::snprintf(text, sizeof text, "  %s: %.2f %% read outside", view.c_str(),
                              100 * outside);
                line += text;
                EXPECT_LE(outside, view == "front" ? kFrontOutsideReached : kProfileOutsideReached)
                    << subject << "/front+" << side << ": of the photo pixels the " << view
                    << " texture read, " << 100 * outside << " % lie outside the reference mask";
            }
            std::printf("%s/front+%s: blank %.3f (beyond the frames %.3f)%s\n", subject,
                        side.c_str(), blank, beyond, line.c_str());
            EXPECT_LE(blank, kBlankReached) << subject << "/front+" << side;
            // A head more than 15 % blank-filled says so in its report (docs/report.md).
            bool filledWarning = false;
            for (const auto& w : out.report["warnings"])
                filledWarning |= w["code"] == "TextureFilled";
            EXPECT_EQ(filledWarning, blank > 0.15) << subject << "/front+" << side;
        }
    }
    std::printf("processed %d of %d straight pairs\n", processed, processed + failed);
    ASSERT_GT(processed, 0) << "no straight pair was processed";
    EXPECT_GE(processed, 36) << "fewer straight pairs finish than docs/texture.md states";
    std::sort(blanks.begin(), blanks.end());
    const double median = blanks[blanks.size() / 2];
    std::printf("blank fraction: median %.3f, max %.3f\n", median, blanks.back());
    EXPECT_LE(median, kBlankMedianReached);
    std::sort(inFrame.begin(), inFrame.end());
    std::printf("blank inside the frames: median %.3f, max %.3f\n", inFrame[inFrame.size() / 2],
                inFrame.back());
    EXPECT_LE(inFrame[inFrame.size() / 2], kInFrameBlankMedianReached);
}
