// `headbooth batch` end to end: the real CLI binary running the real pipeline on sessions made
// from synthetic fixtures (`headbooth fixtures synth`) and stored with SessionStore, exactly as
// the booth daemon stores a capture.
//
// Speed: see batch_pipeline_fixture.h.

#include "batch_pipeline_fixture.h"

using namespace headbooth;
using namespace headbooth::booth;
using namespace headbooth::booth::test;
using namespace std::chrono_literals;

namespace {

// 12 sessions, two with a corrupt raw front image, one whose profile image is gone; `headbooth
// batch --jobs 2` with the real pipeline; then a rerun and `--force`.
TEST_F(batch_pipeline, TwelveFixtureSessionsThreeErrorsGalleryInChromiumRerunAndForce) {
    const auto t0 = Clock::now();
    auto sessions = storeSessions(12, {1, 2});
    ASSERT_EQ(sessions.size(), 12u);
    std::printf("12 sessions stored: %.1f s\n", secondsSince(t0));
    // (3) bit rot: same size, garbage instead of the PNG; (8) a PNG whose header survives but
    // whose image data is overwritten from the middle on (the decoder must notice).
    {
        const fs::path p = sessions[3].path / "front.png";
        const auto size = fs::file_size(p);
        std::ofstream(p, std::ios::binary | std::ios::trunc) << std::string(size, '\x5a');
    }
    {
        const fs::path p = sessions[8].path / "front.png";
        auto bytes = readBytes(p);
        for (std::size_t i = bytes.size() / 3; i < bytes.size(); ++i) bytes[i] = 0;
        std::ofstream(p, std::ios::binary | std::ios::trunc)
            .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    }
    fs::remove(sessions[5].path / "profile.png");
    const std::set<std::string> bad{sessions[3].id, sessions[5].id, sessions[8].id};
    const auto [version, hash] = versionAndHash("etc");

    const CliRun r = batch("etc", "first", {"--jobs", "2"});
    RecordProperty("first_run_seconds", std::to_string(r.seconds));
    std::printf("first run (12 sessions, --jobs 2): %.1f s\n", r.seconds);
    EXPECT_EQ(r.status, 1) << r.out << r.err;
    EXPECT_NE(r.out.find("9 processed"), std::string::npos) << r.out;
    for (const auto& id : bad) EXPECT_NE(r.out.find(id), std::string::npos) << r.out;

    const auto j = summary("first");
    ASSERT_TRUE(j.is_object()) << "no summary JSON";
    EXPECT_EQ(j["pipeline_version"], version);
    EXPECT_EQ(j["config_hash"], hash);
    EXPECT_EQ(j["counts"]["processed"], 9);
    EXPECT_EQ(j["counts"]["failed"], 2);
    EXPECT_EQ(j["counts"]["broken"], 1);
    EXPECT_EQ(j["sessions"].size(), 12u);
    auto byId = sessionsById(j);
    for (const int i : {3, 8}) {
        const auto& s = byId[sessions[i].id];
        EXPECT_EQ(s["outcome"], "failed") << s.dump();
        EXPECT_EQ(s["error_code"], "CorruptImage") << s.dump();
        EXPECT_NE(s["reason"].get<std::string>().find("front.png"), std::string::npos) << s.dump();
        // Recorded in the session too: output/ holds only the failure report.
        const auto report = nlohmann::json::parse(
            readText(sessions[i].path / "output" / "report.json"), nullptr, false);
        ASSERT_TRUE(report.is_object()) << sessions[i].id;
        EXPECT_EQ(report["error"]["code"], "CorruptImage");
        EXPECT_EQ(snapshot(sessions[i].path / "output").size(), 1u) << sessions[i].id;
    }
    {
        const auto& s = byId[sessions[5].id];
        EXPECT_EQ(s["outcome"], "broken") << s.dump();
        EXPECT_NE(s["reason"].get<std::string>().find("profile.png"), std::string::npos)
            << s.dump();
        // Reported, never touched: no output, the remaining raw files as they were.
        EXPECT_FALSE(fs::exists(sessions[5].path / "output"));
        EXPECT_TRUE(fs::exists(sessions[5].path / "front.png"));
        EXPECT_TRUE(fs::exists(sessions[5].path / "capture.json"));
    }
    std::map<std::string, fs::file_time_type> reportTimes;
    for (std::size_t i = 0; i < sessions.size(); ++i) {
        if (bad.count(sessions[i].id)) continue;
        EXPECT_EQ(byId[sessions[i].id]["outcome"], "processed") << sessions[i].id;
        EXPECT_EQ(completeOutputProblem(sessions[i].path / "output", hash, 256), "")
            << sessions[i].id;
        reportTimes[sessions[i].id] = fs::last_write_time(sessions[i].path / "output/report.json");
    }

    // The gallery: failed and broken first, one preview per processed session, and every
    // preview really loads in a browser.
    const fs::path gallery = dir_ / "reports" / "first" / "index.html";
    ASSERT_TRUE(fs::exists(gallery));
    const std::string html = readText(gallery);
    for (const auto& id : bad) EXPECT_LT(html.find(id), html.find(sessions[0].id)) << id;
    std::vector<std::pair<int, int>> expectedSizes;  // of each <img>, in page order
    const std::regex src(R"re(<img[^>]*src="([^"]+)")re");
    for (auto it = std::sregex_iterator(html.begin(), html.end(), src);
         it != std::sregex_iterator(); ++it) {
        auto img = core::readImage((gallery.parent_path() / (*it)[1].str()).string());
        ASSERT_TRUE(img.ok()) << (*it)[1].str();
        // Each card is the session's turntable contact sheet: 4×2 tiles of 320×240.
        EXPECT_NE((*it)[1].str().find("output/preview.png"), std::string::npos) << (*it)[1].str();
        EXPECT_EQ(img->width, 1280) << (*it)[1].str();
        EXPECT_EQ(img->height, 480) << (*it)[1].str();
        expectedSizes.emplace_back(img->width, img->height);
    }
    EXPECT_EQ(expectedSizes.size(), 9u) << "one preview per processed session";

    if (const std::string chromium = findChromium(); chromium.empty()) {
        ADD_FAILURE()
            << "chromium not installed (Debian package `chromium`, scripts/deps/batch.txt)";
    } else {
        // Same page in the same directory (same relative image paths), plus a script that
        // marks each <img> with its decoded size after the load event, and a control image that
        // does not exist (must read 0: the check can fail).
        std::string page = html;
        page.insert(page.rfind("</body>"),
                    "<img id=\"control\" alt=\"control\" src=\"does-not-exist.png\">"
                    "<script>window.addEventListener('load',function(){"
                    "for(const i of document.images){i.setAttribute('data-nw',String(i."
                    "naturalWidth));i.setAttribute('data-nh',String(i.naturalHeight));}"
                    "document.body.setAttribute('data-checked','yes');});</script>");
        const fs::path check = gallery.parent_path() / "check.html";
        std::ofstream(check) << page;
        fs::create_directories(dir_ / "chromium-profile");
        const CliRun c = [&] {
            const auto t0 = Clock::now();
            Child ch;
            ch.out = dir_ / "logs" / "chromium.out";
            ch.err = dir_ / "logs" / "chromium.err";
            const std::string cmd =
                "timeout 90 " + chromium +
                " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                " --disable-background-networking --disable-component-update --disable-sync"
                " --virtual-time-budget=5000 --user-data-dir=" +
                (dir_ / "chromium-profile").string() + " --dump-dom file://" + check.string() +
                " >" + ch.out.string() + " 2>" + ch.err.string();
            CliRun res;
            const int st = std::system(cmd.c_str());
            res.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
            res.out = readText(ch.out);
            res.err = readText(ch.err);
            res.seconds = secondsSince(t0);
            return res;
        }();
        std::printf("chromium: %.1f s\n", c.seconds);
        ASSERT_EQ(c.status, 0) << "chromium failed: " << c.err;
        ASSERT_NE(c.out.find("data-checked=\"yes\""), std::string::npos) << c.out.substr(0, 2000);
        const std::regex tag(R"(<img[^>]*>)");
        const std::regex nw(R"re(data-nw="(\d+)")re"), nh(R"re(data-nh="(\d+)")re");
        std::size_t k = 0;
        int control = -1;
        for (auto it = std::sregex_iterator(c.out.begin(), c.out.end(), tag);
             it != std::sregex_iterator(); ++it) {
            const std::string t = it->str();
            std::smatch w, h;
            ASSERT_TRUE(std::regex_search(t, w, nw)) << t;
            ASSERT_TRUE(std::regex_search(t, h, nh)) << t;
            if (t.find("id=\"control\"") != std::string::npos) {
                control = std::stoi(w[1]);
                continue;
            }
            ASSERT_LT(k, expectedSizes.size()) << t;
            EXPECT_EQ(std::stoi(w[1]), expectedSizes[k].first) << "did not load: " << t;
            EXPECT_EQ(std::stoi(h[1]), expectedSizes[k].second) << t;
            ++k;
        }
        EXPECT_EQ(k, expectedSizes.size());
        EXPECT_EQ(control, 0) << "the missing control image must not count as loaded";
    }

    // A rerun skips every processed session (their outputs untouched); the two corrupt ones are
    // tried again (a failed report is selected by default) and fail again at decoding, the broken
    // one is reported again.
    const CliRun again = batch("etc", "rerun", {"--jobs", "2"});
    RecordProperty("rerun_seconds", std::to_string(again.seconds));
    std::printf("rerun: %.1f s\n", again.seconds);
    EXPECT_EQ(again.status, 1) << again.out << again.err;
    const auto j2 = summary("rerun");
    EXPECT_EQ(j2["counts"]["processed"], 0);
    EXPECT_EQ(j2["counts"]["skipped"], 9);
    EXPECT_EQ(j2["counts"]["failed"], 2);
    EXPECT_EQ(j2["counts"]["broken"], 1);
    for (const auto& [id, t] : reportTimes)
        EXPECT_EQ(fs::last_write_time(root_ / id / "output/report.json"), t) << id;
    // Only-missing selects nothing at all here: no model is even loaded.
    const CliRun none = batch("etc", "only-missing", {"--jobs", "2", "--only-missing"});
    std::printf("rerun --only-missing: %.1f s\n", none.seconds);
    EXPECT_EQ(idsWithOutcome(summary("only-missing"), "processed").size(), 0u);

    // --force redoes every readable session (here restricted with --session to three good ones and
    // one corrupt one, to keep the test short; selection is shared).
    std::vector<std::string> forced{"--jobs", "2", "--force"};
    const std::vector<std::string> forcedIds{sessions[0].id, sessions[1].id, sessions[2].id,
                                             sessions[3].id, sessions[5].id};
    for (const auto& id : forcedIds) forced.insert(forced.end(), {"--session", id});
    const CliRun f = batch("etc", "force", forced);
    std::printf("--force on 5 sessions: %.1f s\n", f.seconds);
    EXPECT_EQ(f.status, 1) << f.out << f.err;
    const auto j3 = summary("force");
    EXPECT_EQ(idsWithOutcome(j3, "processed"),
              (std::set<std::string>{sessions[0].id, sessions[1].id, sessions[2].id}));
    EXPECT_EQ(idsWithOutcome(j3, "failed"), (std::set<std::string>{sessions[3].id}));
    EXPECT_EQ(idsWithOutcome(j3, "broken"), (std::set<std::string>{sessions[5].id}));
    EXPECT_EQ(j3["sessions"].size(), 5u);
    for (int i : {0, 1, 2}) {
        EXPECT_NE(fs::last_write_time(sessions[i].path / "output/report.json"),
                  reportTimes[sessions[i].id])
            << "not redone: " << sessions[i].id;
        EXPECT_EQ(completeOutputProblem(sessions[i].path / "output", hash, 256), "");
    }
    EXPECT_EQ(fs::last_write_time(sessions[4].path / "output/report.json"),
              reportTimes[sessions[4].id]);
}

}  // namespace
