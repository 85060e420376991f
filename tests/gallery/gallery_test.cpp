// `headbooth gallery` on three small synthetic pairs, one of them failing: the summary JSON
// (outcomes, codes, order, files) and an index.html whose every image and link exists offline.
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "gallery_util.h"

namespace gallery_test {
namespace {

using json = nlohmann::json;

/// pairs/a: the fixture itself (fixture.json); pairs/b: its photos as front.png + profile.png
/// with a pair.json giving the wrong side (fails: WrongProfileSide); pairs/c: front.png +
/// left.png (the side from the file name).
fs::path makePairs() {
    const fs::path root = scratchDir("gallery_pairs");
    const auto& fx = smallFixture();
    fs::copy(fx, root / "a", fs::copy_options::recursive);
    fs::create_directories(root / "b");
    fs::copy_file(fx / "front.png", root / "b/front.png");
    fs::copy_file(fx / "profile.png", root / "b/profile.png");
    std::ofstream(root / "b/pair.json") << R"({"profile_side": "right"})";
    fs::create_directories(root / "c");
    fs::copy_file(fx / "front.png", root / "c/front.png");
    fs::copy_file(fx / "profile.png", root / "c/left.png");
    return root;
}

const fs::path& pairs() {
    static const fs::path root = makePairs();
    return root;
}

json readJson(const fs::path& p) {
    return json::parse(std::ifstream(p));
}

std::string readText(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

/// Every src= and href= of the page names a file that exists under `dir`, relative to it, or a
/// card of the page (#id).
void expectOfflineReferences(const fs::path& dir, std::size_t minImages) {
    const std::string html = readText(dir / "index.html");
    ASSERT_FALSE(html.empty());
    EXPECT_EQ(html.find("http"), std::string::npos) << "the gallery must work offline";
    static const std::regex ref(R"re((src|href)="([^"]*)")re");
    std::size_t images = 0;
    for (auto it = std::sregex_iterator(html.begin(), html.end(), ref);
         it != std::sregex_iterator(); ++it) {
        const std::string target = (*it)[2];
        if (target.rfind('#', 0) == 0) {
            EXPECT_NE(html.find("id=\"" + target.substr(1) + "\""), std::string::npos) << target;
            continue;
        }
        EXPECT_FALSE(fs::path(target).is_absolute()) << target;
        EXPECT_TRUE(fs::is_regular_file(dir / target)) << target << " missing";
        images += (*it)[1] == "src";
    }
    EXPECT_GE(images, minImages);
}

TEST(Gallery, DetectModeSummaryAndHtml) {
    const fs::path out = scratchDir("gallery_detect");
    const auto r =
        run(cli() + " gallery --pairs " + quoted(pairs()) + " --out " + quoted(out) + " --jobs 2");
    EXPECT_EQ(r.status, 1) << r.output;  // one pair failed
    EXPECT_NE(r.output.find("2 of 3 pairs passed"), std::string::npos) << r.output;
    const json s = readJson(out / "summary.json");
    EXPECT_EQ(s["format"], "headbooth-gallery/1");
    EXPECT_EQ(s["mode"], "detect");
    EXPECT_EQ(s["counts"]["pairs"], 3);
    EXPECT_EQ(s["counts"]["ok"], 2);
    EXPECT_EQ(s["counts"]["failed"], 1);
    EXPECT_EQ(s["counts"]["by_error"]["WrongProfileSide"], 1);
    ASSERT_EQ(s["pairs"].size(), 3u);
    // Failures first.
    const json& bad = s["pairs"][0];
    EXPECT_EQ(bad["id"], "b/front+profile");
    EXPECT_EQ(bad["outcome"], "failed");
    EXPECT_EQ(bad["error"]["code"], "WrongProfileSide");
    EXPECT_EQ(bad["error"]["stage"], "detect");
    EXPECT_NE(bad["error"]["message"].get<std::string>().find("profile camera"), std::string::npos);
    EXPECT_EQ(bad["profile_side"], "right");
    EXPECT_EQ(bad["profile_side_from"], "pair.json");
    std::set<std::string> okIds;
    for (std::size_t i = 1; i < 3; ++i) {
        const json& p = s["pairs"][i];
        EXPECT_EQ(p["outcome"], "ok") << p.dump(1);
        EXPECT_TRUE(p["error"].is_null());
        EXPECT_EQ(p["profile_side"], "left");
        EXPECT_GT(p["timings_ms"]["detect"].get<double>(), 0.0);
        EXPECT_FALSE(p["timings_ms"].contains("fit")) << "detect mode ran the fit";
        okIds.insert(p["id"].get<std::string>());
    }
    EXPECT_EQ(okIds, (std::set<std::string>{"a", "c/front+left"}));
    EXPECT_EQ(s["pairs"][1]["profile_side_from"], "fixture.json");
    EXPECT_EQ(s["pairs"][2]["profile_side_from"], "file name");
    for (const auto& p : s["pairs"]) {
        for (const char* k : {"overlay_front", "overlay_profile", "report"})
            EXPECT_TRUE(fs::is_regular_file(out / p["files"][k].get<std::string>()))
                << p["id"] << " " << k;
        EXPECT_TRUE(p["files"]["turntable"].is_null());
        EXPECT_TRUE(p["warnings"].is_array());
    }
    auto photo = core::readImage((smallFixture() / "front.png").string());
    ASSERT_TRUE(photo);
    expectFailureOverlay(out / bad["files"]["overlay_profile"].get<std::string>(), *photo);
    expectOfflineReferences(out, 6);
    // The failing pair's card comes first and says why.
    const std::string html = readText(out / "index.html");
    const auto badAt = html.find("b/front+profile"), okAt = html.find("c/front+left");
    ASSERT_NE(badAt, std::string::npos);
    ASSERT_NE(okAt, std::string::npos);
    EXPECT_LT(badAt, okAt);
    EXPECT_NE(html.find("WrongProfileSide"), std::string::npos);

    // A second run into the same folder replaces the gallery; --match keeps some pairs.
    const auto r2 = run(cli() + " gallery --pairs " + quoted(pairs()) + " --out " + quoted(out) +
                        " --match '^c/'");
    EXPECT_EQ(r2.status, 0) << r2.output;
    const json s2 = readJson(out / "summary.json");
    EXPECT_EQ(s2["counts"]["pairs"], 1);
    EXPECT_FALSE(fs::exists(out / "pairs" / "b_front+profile"));
    expectOfflineReferences(out, 2);
}

TEST(Gallery, WrongSideRefusesEveryPair) {
    const fs::path out = scratchDir("gallery_wrong_side");
    const auto r = run(cli() + " gallery --pairs " + quoted(pairs()) + " --out " + quoted(out) +
                       " --wrong-side --match '^(a|c/)'");
    EXPECT_EQ(r.status, 1) << r.output;
    const json s = readJson(out / "summary.json");
    EXPECT_TRUE(s["wrong_side"].get<bool>());
    EXPECT_EQ(s["counts"]["pairs"], 2);
    EXPECT_EQ(s["counts"]["by_error"]["WrongProfileSide"], 2) << s.dump(1);
    for (const auto& p : s["pairs"]) EXPECT_EQ(p["profile_side"], "right");
}

TEST(Gallery, ProcessModeHasTurntable) {
    const fs::path out = scratchDir("gallery_process");
    const fs::path cfg = scratchDir("gallery_process_config") / "small.toml";  // removed on exit
    std::ofstream(cfg) << "[pipeline.texture]\nsize = 512\n";
    const auto r = run(cli() + " --config " + quoted(cfg) + " gallery --pairs " + quoted(pairs()) +
                       " --out " + quoted(out) + " --mode process --match '^a$'");
    EXPECT_EQ(r.status, 0) << r.output;
    const json s = readJson(out / "summary.json");
    ASSERT_EQ(s["pairs"].size(), 1u);
    const json& p = s["pairs"][0];
    EXPECT_EQ(p["outcome"], "ok") << p.dump(1);
    for (const char* stage : {"detect", "fit", "texture"})
        EXPECT_TRUE(p["timings_ms"].contains(stage)) << stage;
    // The turntable, unless this machine has no headless GL (then a warning says so).
    bool previewFailed = false;
    for (const auto& w : p["warnings"]) previewFailed |= w["code"] == "PreviewFailed";
    if (!previewFailed) {
        EXPECT_TRUE(fs::is_regular_file(out / p["files"]["turntable"].get<std::string>()));
    }
    expectOfflineReferences(out, previewFailed ? 2 : 3);
}

TEST(Gallery, UsageErrors) {
    const fs::path empty = scratchDir("gallery_empty");
    const fs::path out = scratchDir("gallery_usage");
    auto r = run(cli() + " gallery --pairs " + quoted(empty) + " --out " + quoted(out / "g"));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find("no pairs found"), std::string::npos) << r.output;
    // A folder that is not a gallery is not overwritten.
    std::ofstream(out / "precious.txt") << "keep";
    r = run(cli() + " gallery --pairs " + quoted(pairs()) + " --out " + quoted(out));
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_TRUE(fs::exists(out / "precious.txt"));
}

}  // namespace
}  // namespace gallery_test
