// A batch over 12 synthetic sessions (two corrupt raw images, one missing profile) with two workers
// records the three errors, writes the summary JSON and the gallery, and the gallery's preview
// images really load in a browser (headless Chromium).
//
// The processor here decodes both raw images for real (so corrupt ones fail for real) and writes
// a real contact sheet PNG (front | profile side by side) and report.json, the files the runner
// and gallery look for in a processed session.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>

#include <gtest/gtest.h>

#include "batch_test_util.h"
#include "headbooth/booth/batch.h"
#include "headbooth/pipeline/core/image.h"

using namespace headbooth;
using namespace headbooth::booth;
using namespace headbooth::booth::test;
namespace core = headbooth::pipeline::core;

namespace {

constexpr int kW = 80, kH = 60;  // raw image size; the contact sheet is 2kW x kH

class ContactSheetProcessor : public SessionProcessor {
  public:
    Result<void> process(const SessionInfo& s, const fs::path& out, const CancelToken&) override {
        nlohmann::json report = {
            {"pipeline_version", "test-1"}, {"config_hash", "h"}, {"error", nullptr}};
        auto fail = [&](const Error& e) -> Result<void> {
            report["error"] = {{"code", e.code}, {"message", e.message}};
            std::ofstream(out / "report.json") << report.dump();
            return e;
        };
        auto front = core::readImage((s.path / "front.png").string());
        if (!front) return fail(front.error());
        auto profile = core::readImage((s.path / "profile.png").string());
        if (!profile) return fail(profile.error());
        core::Image8 sheet(front->width + profile->width, std::max(front->height, profile->height),
                           3, 0);
        for (int y = 0; y < front->height; ++y)
            for (int x = 0; x < front->width; ++x)
                for (int c = 0; c < 3; ++c) sheet.at(x, y, c) = front->at(x, y, c);
        for (int y = 0; y < profile->height; ++y)
            for (int x = 0; x < profile->width; ++x)
                for (int c = 0; c < 3; ++c) sheet.at(front->width + x, y, c) = profile->at(x, y, c);
        if (auto w = core::writeImage((out / "contact_sheet.png").string(), sheet); !w)
            return fail(w.error());
        report["metrics"] = {{"sheet_width", sheet.width}, {"sheet_height", sheet.height}};
        std::ofstream(out / "report.json") << report.dump();
        return {};
    }
};

/// A distinct, recognisable picture per session (colour ramp keyed by `n`).
std::vector<std::uint8_t> pngFor(const fs::path& scratch, int n, bool profile) {
    core::Image8 img(kW, kH, 3, 0);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            img.at(x, y, 0) = std::uint8_t(40 + 15 * n);
            img.at(x, y, 1) = std::uint8_t(x * 255 / kW);
            img.at(x, y, 2) = std::uint8_t(profile ? 255 - y * 255 / kH : y * 255 / kH);
        }
    const fs::path p = scratch / "tmp.png";
    EXPECT_TRUE(core::writeImage(p.string(), img).ok());
    auto bytes = readBytes(p);
    fs::remove(p);
    return bytes;
}

/// Runs `cmd` through the shell and returns its stdout (empty on failure to start).
std::string capture(const std::string& cmd, int* status) {
    std::string out;
    FILE* f = ::popen(cmd.c_str(), "r");
    if (!f) return out;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) out.append(buf, n);
    *status = ::pclose(f);
    return out;
}

class batch_gallery : public ::testing::Test {
  protected:
    void SetUp() override {
        dir_ =
            fs::temp_directory_path() / ("headbooth-batch-gallery-" + std::to_string(::getpid()));
        fs::remove_all(dir_);
        fs::create_directories(dir_);
    }
    void TearDown() override {
        // Kept on failure, or on request to look at the gallery: HEADBOOTH_KEEP_TEST_DIR=1.
        if (!HasFailure() && !std::getenv("HEADBOOTH_KEEP_TEST_DIR")) fs::remove_all(dir_);
    }
    fs::path dir_;
};

TEST_F(batch_gallery, TwelveSessionsThreeErrorsGalleryImagesLoadInChromium) {
    SessionStore store(dir_ / "sessions");
    std::vector<SessionInfo> sessions;
    for (int i = 0; i < 12; ++i) {
        auto s = store.create(
            {{"front.png", pngFor(dir_, i, false)}, {"profile.png", pngFor(dir_, i, true)}},
            {{"n", i}});
        ASSERT_TRUE(s.ok()) << s.error().message;
        sessions.push_back(*s);
    }
    // Two corrupt raw images (same size, garbage bytes) and one capture without its profile.
    for (int i : {3, 8}) {
        const auto size = fs::file_size(sessions[i].path / "front.png");
        std::ofstream(sessions[i].path / "front.png", std::ios::binary | std::ios::trunc)
            << std::string(size, '\x5a');
    }
    fs::remove(sessions[5].path / "profile.png");

    BatchOptions o;
    o.root = dir_ / "sessions";
    o.jobs = 2;
    o.pipelineVersion = "test-1";
    o.configHash = "h";
    o.reportDir = dir_ / "report";
    BatchSummary summary =
        BatchRunner(o, [] { return std::make_unique<ContactSheetProcessor>(); }).run();

    EXPECT_TRUE(summary.anyFailed()) << "`headbooth batch` exits 1 on this";
    EXPECT_EQ(summary.processed, 9);
    EXPECT_EQ(summary.failed, 2);
    EXPECT_EQ(summary.broken, 1);
    std::set<std::string> bad;
    for (const auto& r : summary.sessions)
        if (r.outcome == Outcome::Failed || r.outcome == Outcome::Broken) {
            bad.insert(r.id);
            EXPECT_FALSE(r.reason.empty()) << r.id;
        }
    EXPECT_EQ(bad, (std::set<std::string>{sessions[3].id, sessions[5].id, sessions[8].id}));

    // The summary JSON names every session with its outcome; the errors carry their reasons.
    ASSERT_TRUE(fs::exists(summary.summaryJson));
    EXPECT_TRUE(std::regex_match(summary.summaryJson.filename().string(),
                                 std::regex(R"(batch-\d{8}-\d{6}\.json)")));
    const auto j = nlohmann::json::parse(readText(summary.summaryJson));
    EXPECT_EQ(j["counts"]["processed"], 9);
    EXPECT_EQ(j["counts"]["failed"], 2);
    EXPECT_EQ(j["counts"]["broken"], 1);
    ASSERT_EQ(j["sessions"].size(), 12u);
    for (const auto& s : j["sessions"])
        if (bad.count(s["id"].get<std::string>())) {
            EXPECT_NE(s["outcome"], "processed");
            EXPECT_FALSE(s["reason"].get<std::string>().empty());
        }
    // The failures are recorded in the sessions; the broken capture is left as it was.
    EXPECT_EQ(store.open(sessions[3].id)->state, SessionState::Failed);
    EXPECT_EQ(store.open(sessions[8].id)->state, SessionState::Failed);
    EXPECT_EQ(store.open(sessions[5].id)->state, SessionState::Incomplete);
    EXPECT_TRUE(fs::exists(sessions[5].path / "front.png"));

    ASSERT_TRUE(fs::exists(summary.galleryHtml));
    const std::string html = readText(summary.galleryHtml);
    EXPECT_LT(html.find(sessions[3].id), html.find(sessions[0].id)) << "failed ones come first";
    std::size_t imgs = 0;
    for (std::size_t p = 0; (p = html.find("<img ", p)) != std::string::npos; ++p) ++imgs;
    EXPECT_EQ(imgs, 9u) << "one preview per processed session";

    const std::string chromium = findChromium();
    if (chromium.empty()) GTEST_SKIP() << "chromium not installed (scripts/deps/batch.txt)";

    // Same page, same directory (so the same relative image paths), plus a script that marks
    // every <img> with its decoded width once the page has loaded, and one control image that
    // does not exist (must come out as 0, proving the check can fail).
    std::string page = html;
    const std::string probe =
        "<img id=\"control\" alt=\"control\" src=\"does-not-exist.png\">"
        "<script>window.addEventListener('load',function(){"
        "for(const i of document.images){i.setAttribute('data-nw',String(i.naturalWidth));"
        "i.setAttribute('data-nh',String(i.naturalHeight));}"
        "document.body.setAttribute('data-checked','yes');});</script>";
    page.insert(page.rfind("</body>"), probe);
    const fs::path check = summary.galleryHtml.parent_path() / "check.html";
    std::ofstream(check) << page;
    const fs::path profileDir = dir_ / "chromium-profile";
    fs::create_directories(profileDir);
    const std::string cmd =
        "timeout 90 " + chromium +
        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
        " --disable-background-networking --disable-component-update --disable-sync"
        " --virtual-time-budget=5000 --user-data-dir=" +
        profileDir.string() + " --dump-dom file://" + check.string() + " 2>" +
        (dir_ / "chromium.log").string();
    int status = -1;
    const std::string dom = capture(cmd, &status);
    ASSERT_EQ(status, 0) << "chromium failed: " << readText(dir_ / "chromium.log");
    ASSERT_NE(dom.find("data-checked=\"yes\""), std::string::npos) << dom.substr(0, 2000);

    const std::regex tag(R"(<img[^>]*>)");
    const std::regex nw(R"re(data-nw="(\d+)")re"), nh(R"re(data-nh="(\d+)")re");
    int loaded = 0, control = -1;
    for (auto it = std::sregex_iterator(dom.begin(), dom.end(), tag); it != std::sregex_iterator();
         ++it) {
        const std::string t = it->str();
        std::smatch w, h;
        ASSERT_TRUE(std::regex_search(t, w, nw)) << t;
        ASSERT_TRUE(std::regex_search(t, h, nh)) << t;
        if (t.find("id=\"control\"") != std::string::npos) {
            control = std::stoi(w[1]);
            continue;
        }
        EXPECT_EQ(std::stoi(w[1]), 2 * kW) << "preview did not load in chromium: " << t;
        EXPECT_EQ(std::stoi(h[1]), kH) << t;
        if (std::stoi(w[1]) == 2 * kW) ++loaded;
    }
    EXPECT_EQ(loaded, 9);
    EXPECT_EQ(control, 0) << "the missing control image must not count as loaded";
}

}  // namespace
