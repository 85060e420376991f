// `headbooth detect` and `headbooth process` write both overlays, with the reason, when
// detection fails: a profile given with the wrong side, a blank front photo.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "gallery_util.h"

namespace gallery_test {
namespace {

using json = nlohmann::json;

json readJson(const fs::path& p) {
    return json::parse(std::ifstream(p));
}

std::set<std::string> listing(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

/// The share of the photo's pixels that the overlay (caption band above it) draws over: the
/// silhouette's tint and outline change the blue channel.
double tintedFraction(const fs::path& overlay, const core::Image8& photo) {
    auto ov = core::readImage(overlay.string());
    if (!ov || ov->height < photo.height) return 0;
    const int band = ov->height - photo.height;
    long differing = 0;
    for (int y = 0; y < photo.height; ++y)
        for (int x = 0; x < photo.width; ++x)
            differing += std::abs(int(ov->at(x, y + band, 2)) - int(photo.at(x, y, 2))) > 20;
    return double(differing) / (double(photo.width) * photo.height);
}

/// A uniform grey picture of the fixture's size: detection refuses it (UniformImage).
fs::path blankPhoto(const fs::path& dir) {
    auto front = core::readImage((smallFixture() / "front.png").string());
    EXPECT_TRUE(front);
    core::Image8 blank(front->width, front->height, 3, 128);
    const fs::path p = dir / "blank.png";
    EXPECT_TRUE(core::writeImage(p.string(), blank));
    return p;
}

/// `command` (detect or process) on the fixture (a left profile) told that it is a right one.
headbooth::test::CommandResult runWrongSide(const std::string& command, const fs::path& out) {
    const auto& fx = smallFixture();
    return run(cli() + " " + command + " --front " + quoted(fx / "front.png") + " --profile " +
               quoted(fx / "profile.png") + " --profile-side right --out " + quoted(out));
}

TEST(FailureOverlays, DetectWrongProfileSide) {
    const fs::path out = scratchDir("gallery_detect_wrong_side");
    const auto& fx = smallFixture();
    const auto r = runWrongSide("detect", out);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("WrongProfileSide"), std::string::npos) << r.output;
    const json j = readJson(out / "detect.json");
    EXPECT_EQ(j["error"]["code"], "WrongProfileSide") << j.dump(1);
    EXPECT_NE(j["error"]["message"].get<std::string>().find("profile camera"), std::string::npos);
    auto front = core::readImage((fx / "front.png").string());
    auto profile = core::readImage((fx / "profile.png").string());
    ASSERT_TRUE(front && profile);
    expectFailureOverlay(out / "overlay_front.png", *front);
    expectFailureOverlay(out / "overlay_profile.png", *profile);
    // The profile silhouette was found before the side check refused it: it is drawn.
    EXPECT_GT(tintedFraction(out / "overlay_profile.png", *profile), 0.02)
        << "the profile overlay shows no silhouette";
}

TEST(FailureOverlays, DetectHeadCutByTheTopBorder) {
    // The profile without its top quarter: the head touches the top border (FaceCut). The
    // overlay shows the refused silhouette, so that one sees where it meets the border.
    const auto& fx = smallFixture();
    auto profile = core::readImage((fx / "profile.png").string());
    ASSERT_TRUE(profile);
    const int top = profile->height / 4;
    core::Image8 cut(profile->width, profile->height - top, 3);
    for (int y = 0; y < cut.height; ++y)
        std::copy(profile->row(y + top), profile->row(y + top) + 3 * cut.width, cut.row(y));
    const fs::path in = scratchDir("gallery_cut_in"), out = scratchDir("gallery_cut");
    ASSERT_TRUE(core::writeImage((in / "profile.png").string(), cut));
    const auto r = run(cli() + " detect --front " + quoted(fx / "front.png") + " --profile " +
                       quoted(in / "profile.png") + " --out " + quoted(out));
    EXPECT_EQ(r.status, 2) << r.output;
    const json j = readJson(out / "detect.json");
    EXPECT_EQ(j["error"]["code"], "FaceCut") << j.dump(1);
    EXPECT_NE(j["error"]["message"].get<std::string>().find("top"), std::string::npos);
    expectFailureOverlay(out / "overlay_profile.png", cut);
    EXPECT_GT(tintedFraction(out / "overlay_profile.png", cut), 0.02)
        << "the refused profile silhouette is not drawn";
}

/// `command` (detect or process) on a blank front photo: refused as UniformImage in `file`
/// (detect.json or report.json), both overlays written with the reason.
void expectBlankFrontOverlays(const std::string& command, const char* file) {
    const fs::path out = scratchDir("gallery_" + command + "_blank");
    const fs::path blank = blankPhoto(scratchDir(out.filename().string() + "_in"));
    const auto& fx = smallFixture();
    const auto r = run(cli() + " " + command + " --front " + quoted(blank) + " --profile " +
                       quoted(fx / "profile.png") + " --out " + quoted(out));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(readJson(out / file)["error"]["code"], "UniformImage");
    auto profile = core::readImage((fx / "profile.png").string());
    ASSERT_TRUE(profile);
    expectFailureOverlay(out / "overlay_front.png", *profile);  // same size as the profile
    expectFailureOverlay(out / "overlay_profile.png", *profile);
}

TEST(FailureOverlays, DetectBlankFront) {
    expectBlankFrontOverlays("detect", "detect.json");
}

TEST(FailureOverlays, ProcessWrongProfileSide) {
    const fs::path out = scratchDir("gallery_process_wrong_side");
    const auto& fx = smallFixture();
    const auto r = runWrongSide("process", out);
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_EQ(listing(out),
              (std::set<std::string>{"overlay_front.png", "overlay_profile.png", "report.json"}));
    const json rep = readJson(out / "report.json");
    EXPECT_EQ(rep["error"]["code"], "WrongProfileSide");
    EXPECT_EQ(rep["error"]["stage"], "detect");
    EXPECT_EQ(rep["outputs"]["overlay_front"], "overlay_front.png");
    EXPECT_EQ(rep["outputs"]["overlay_profile"], "overlay_profile.png");
    auto front = core::readImage((fx / "front.png").string());
    ASSERT_TRUE(front);
    expectFailureOverlay(out / "overlay_front.png", *front);
    expectFailureOverlay(out / "overlay_profile.png", *front);
}

TEST(FailureOverlays, ProcessBlankFront) {
    expectBlankFrontOverlays("process", "report.json");
}

}  // namespace
}  // namespace gallery_test
