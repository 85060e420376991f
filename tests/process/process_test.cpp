// `headbooth process` end to end: a full run on a small synthetic fixture, every bad input
// (exit code, message, nothing but report.json — and the overlays once detection ran — in --out),
// every report validated against docs/report.schema.json (Ajv), and PipelineSessionProcessor on a
// stored session.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <sys/stat.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "headbooth/booth/pipeline_processor.h"
#include "headbooth/booth/session_store.h"
#include "headbooth/config/config.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth_test/paths.h"
#include "headbooth_test/scratch.h"

using headbooth::Errc;

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
namespace core = headbooth::pipeline::core;

std::string cli() {
    const char* e = std::getenv("HEADBOOTH_CLI");
    return e ? e : (headbooth::test::binaryDir() / "bin/headbooth").string();
}

struct Run {
    int exit = -1;
    std::string out;  // stdout + stderr
};

Run sh(const std::string& cmd) {
    Run r;
    FILE* p = popen((cmd + " 2>&1").c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf{};
    while (std::size_t n = std::fread(buf.data(), 1, buf.size(), p)) r.out.append(buf.data(), n);
    const int st = pclose(p);
    r.exit = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

std::string q(const fs::path& p) {
    return "'" + p.string() + "'";
}

const fs::path& tmpRoot() {
    static const headbooth::test::ScratchDir root("headbooth-process-test-");
    return root.path();
}

/// The standard 1600×1200 fixture (seed 1, generated once per build tree, so a new template
/// gets a new fixture) and a 512² atlas config. ctest runs these tests as parallel processes:
/// each generates into a private directory and renames it into place, so a process sees either
/// no fixture or a complete one; the loser of a race drops its copy.
const fs::path& fixture() {
    static const fs::path dir = [] {
        const fs::path d = headbooth::test::binaryDir() / "tests/process/fixture-1600x1200-s1";
        if (!fs::exists(d / "fixture.json")) {
            const fs::path mine = d.string() + ".tmp-" + std::to_string(getpid());
            fs::remove_all(mine);
            fs::create_directories(d.parent_path());
            auto r = sh(cli() + " fixtures synth --seed 1 --out " + q(mine));
            if (r.exit != 0) throw std::runtime_error("fixtures synth failed: " + r.out);
            std::error_code ec;
            fs::rename(mine, d, ec);  // fails when another process got there first
            if (ec) fs::remove_all(mine);
            if (!fs::exists(d / "fixture.json"))
                throw std::runtime_error(d.string() + ": no fixture after generating it");
        }
        return d;
    }();
    return dir;
}

const fs::path& smallConfig() {
    static const fs::path p = [] {
        const fs::path c = tmpRoot() / "small.toml";
        std::ofstream(c) << "[pipeline.texture]\nsize = 512\n";
        return c;
    }();
    return p;
}

std::set<std::string> listing(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

json readJson(const fs::path& p) {
    return json::parse(std::ifstream(p));
}

/// Validates with tools/validate-json.mjs (Ajv, draft 2020-12).
void expectValidReport(const fs::path& report) {
    ASSERT_TRUE(fs::exists(report)) << report;
    const std::string src = headbooth::test::sourceDir().string();
    auto r = sh("node " + src + "/tools/validate-json.mjs " + src + "/docs/report.schema.json " +
                q(report));
    EXPECT_EQ(r.exit, 0) << report << ":\n" << r.out;
}

const std::set<std::string> kReportOnly{"report.json"};
/// What a run refused by detection leaves: the report and the overlays that show why.
const std::set<std::string> kReportAndOverlays{"report.json", "overlay_front.png",
                                               "overlay_profile.png"};

/// A failed run: the exit code, a message naming the input, only report.json in --out (and the
/// overlays once detection ran), with the error code.
void expectRefused(const Run& r, const fs::path& out, int exitCode, const std::string& code,
                   const std::string& messagePart,
                   const std::set<std::string>& files = kReportOnly) {
    EXPECT_EQ(r.exit, exitCode) << r.out;
    EXPECT_NE(r.out.find(code), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(messagePart), std::string::npos) << r.out;
    ASSERT_TRUE(fs::is_directory(out));
    EXPECT_EQ(listing(out), files);
    const json rep = readJson(out / "report.json");
    ASSERT_TRUE(rep["error"].is_object()) << rep.dump(2);
    EXPECT_EQ(rep["error"]["code"], code);
    expectValidReport(out / "report.json");
}

Run process(const std::string& args, const fs::path& out) {
    return sh(cli() + " --config " + q(smallConfig()) + " process " + args + " --out " + q(out));
}

TEST(Process, FixtureEndToEnd) {
    const fs::path out = tmpRoot() / "fixture-run";
    auto r = process("--fixture " + q(fixture()) + " --formats glb,obj", out);
    ASSERT_EQ(r.exit, 0) << r.out;
    const auto files = listing(out);
    for (const char* f : {"head.glb", "head.obj", "head.mtl", "texture.png", "normal.png",
                          "overlay_front.png", "overlay_profile.png", "report.json"})
        EXPECT_TRUE(files.count(f)) << f << " missing; have " << r.out;
    for (const auto& f : files) EXPECT_NE(f[0], '.') << "left-over hidden file " << f;
    const json rep = readJson(out / "report.json");
    EXPECT_TRUE(rep["error"].is_null());
    EXPECT_EQ(rep["config_hash"].get<std::string>().size(), 16u);
    for (const char* s : {"decode", "detect", "fit", "texture", "export", "total"})
        EXPECT_TRUE(rep["timings_ms"].contains(s)) << s;
    double steps = 0;
    for (const char* s : {"surface", "mapping", "lighting", "lines", "merge", "compensation",
                          "blank", "normal", "metrics"}) {
        ASSERT_TRUE(rep["metrics"]["texture_steps_ms"].contains(s)) << s;
        steps += rep["metrics"]["texture_steps_ms"][s].get<double>();
    }
    EXPECT_GT(steps, 0.0);
    EXPECT_LE(steps, rep["timings_ms"]["texture"].get<double>());
    EXPECT_GT(rep["metrics"]["silhouette_iou"]["front"].get<double>(), 0.9);
    EXPECT_GT(rep["metrics"]["silhouette_iou"]["profile"].get<double>(), 0.9);
    EXPECT_LT(rep["metrics"]["landmark_rms_px"]["front"].get<double>(), 10.0);
    EXPECT_TRUE(rep["metrics"].contains("texture_psnr_db"));  // --fixture scores the texture
    EXPECT_EQ(rep["detection"]["front"]["landmarks"].size(), 68u);
    EXPECT_EQ(rep["views"]["front"]["P"].size(), 3u);
    auto tex = core::readImage((out / "texture.png").string());
    ASSERT_TRUE(tex);
    EXPECT_EQ(tex->width, 512);
    expectValidReport(out / "report.json");

    // The same pair given as files, with the same config, hashes the same.
    const fs::path out2 = tmpRoot() / "pair-run";
    auto r2 = process("--front " + q(fixture() / "front.png") + " --profile " +
                          q(fixture() / "profile.png") + " --profile-side left --formats glb",
                      out2);
    ASSERT_EQ(r2.exit, 0) << r2.out;
    const json rep2 = readJson(out2 / "report.json");
    EXPECT_EQ(rep2["config_hash"], rep["config_hash"]);
    EXPECT_FALSE(fs::exists(out2 / "head.obj"));
    expectValidReport(out2 / "report.json");
}

TEST(Process, OutIsReplacedAsAWhole) {
    const fs::path out = tmpRoot() / "reused-out";
    auto r = process("--fixture " + q(fixture()) + " --formats glb,dae,obj", out);
    ASSERT_EQ(r.exit, 0) << r.out;
    ASSERT_TRUE(fs::exists(out / "head.dae"));
    // Fewer formats: the old head.dae / head.obj do not stay beside the new head.glb.
    r = process("--fixture " + q(fixture()) + " --formats glb", out);
    ASSERT_EQ(r.exit, 0) << r.out;
    EXPECT_EQ(listing(out),
              (std::set<std::string>{"head.glb", "normal.png", "overlay_front.png",
                                     "overlay_profile.png", "report.json", "texture.png"}));
    // A file of the set turned into a directory does not stop the swap, and a failed run
    // leaves its report alone: no old head beside the new error.
    fs::remove(out / "texture.png");
    fs::create_directories(out / "texture.png" / "x");
    r = process("--front /nonexistent/front.jpg --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "NotFound", "/nonexistent/front.jpg");
    r = process("--fixture " + q(fixture()) + " --formats glb", out);
    ASSERT_EQ(r.exit, 0) << r.out;
    EXPECT_TRUE(fs::is_regular_file(out / "texture.png"));
    EXPECT_TRUE(readJson(out / "report.json")["error"].is_null());
    for (const auto& e : fs::directory_iterator(tmpRoot()))
        EXPECT_EQ(e.path().filename().string().find(".reused-out.staging-"), std::string::npos)
            << "left-over staging directory " << e.path();
    // A directory that is not a previous output set is refused and left as it was.
    const fs::path mine = tmpRoot() / "not-an-output";
    fs::create_directories(mine);
    std::ofstream(mine / "notes.txt") << "mine";
    r = process("--fixture " + q(fixture()), mine);
    EXPECT_EQ(r.exit, 2) << r.out;
    EXPECT_NE(r.out.find("BadOutput: --out " + mine.string() +
                         " holds files but is not a previous output"),
              std::string::npos)
        << r.out;
    EXPECT_EQ(listing(mine), std::set<std::string>{"notes.txt"});
}

TEST(ProcessBadInput, MissingFile) {
    const fs::path out = tmpRoot() / "missing";
    auto r =
        process("--front /nonexistent/front.jpg --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "NotFound", "/nonexistent/front.jpg");
    EXPECT_NE(r.out.find("front photograph"), std::string::npos) << r.out;
}

TEST(ProcessBadInput, UnreadablePhotoIsNamedAsSuch) {
    // A FIFO once blocked the header probe; a photo without read permission read as corrupt.
    const fs::path fifo = tmpRoot() / "fifo.png";
    fs::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    const fs::path out = tmpRoot() / "unreadable";
    auto r = process("--front " + q(fifo) + " --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "Unreadable", fifo.string() + ": not a regular file");
    if (::geteuid() != 0) {  // root reads any file
        const fs::path locked = tmpRoot() / "locked.png";
        fs::copy_file(fixture() / "front.png", locked, fs::copy_options::overwrite_existing);
        fs::permissions(locked, fs::perms::none);
        r = process("--front " + q(locked) + " --profile " + q(fixture() / "profile.png"), out);
        expectRefused(r, out, 2, "Unreadable", "Permission denied");
    }
}

TEST(ProcessBadInput, ZeroByteFile) {
    const fs::path out = tmpRoot() / "zero";
    const fs::path empty = tmpRoot() / "empty.png";
    std::ofstream(empty).close();
    auto r = process("--front " + q(fixture() / "front.png") + " --profile " + q(empty), out);
    expectRefused(r, out, 2, "CorruptImage", "empty.png");
    EXPECT_NE(r.out.find("profile photograph"), std::string::npos) << r.out;
}

TEST(ProcessBadInput, TruncatedJpeg) {
    auto img = core::readImage((fixture() / "front.png").string());
    ASSERT_TRUE(img);
    const fs::path jpg = tmpRoot() / "front_full.jpg";
    ASSERT_TRUE(core::writeImage(jpg.string(), *img, 90));
    std::ifstream in(jpg, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const fs::path cut = tmpRoot() / "front_truncated.jpg";
    std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() / 3));
    const fs::path out = tmpRoot() / "truncated";
    auto r = process("--front " + q(cut) + " --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "CorruptImage", "front_truncated.jpg");
}

TEST(ProcessBadInput, JpegWithAZeroedMiddleIsCorruptNotFaceless) {
    // The whole file is there (end-of-image marker included) but its middle third is zeroed:
    // libjpeg decodes it with a warning only. It must be refused as damaged, not as "no face".
    auto img = core::readImage((fixture() / "front.png").string());
    ASSERT_TRUE(img);
    const fs::path jpg = tmpRoot() / "front_zeroed.jpg";
    ASSERT_TRUE(core::writeImage(jpg.string(), *img, 90));
    std::string bytes;
    {
        std::ifstream in(jpg, std::ios::binary);
        bytes.assign((std::istreambuf_iterator<char>(in)), {});
    }
    for (std::size_t i = bytes.size() / 3; i < 2 * bytes.size() / 3; ++i) bytes[i] = '\0';
    std::ofstream(jpg, std::ios::binary | std::ios::trunc) << bytes;
    const fs::path out = tmpRoot() / "zeroed";
    auto r = process("--front " + q(jpg) + " --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "CorruptImage", "front_zeroed.jpg");
    EXPECT_NE(r.out.find("damaged"), std::string::npos) << r.out;
}

TEST(ProcessBadInput, CorruptPng) {
    // A real PNG whose compressed pixel data is overwritten: the header is fine, decoding fails.
    std::ifstream in(fixture() / "profile.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    ASSERT_GT(bytes.size(), 20000u);
    for (std::size_t i = 2000; i < 12000; ++i) bytes[i] = char((i * 131) & 0xff);
    const fs::path bad = tmpRoot() / "garbage.png";
    std::ofstream(bad, std::ios::binary) << bytes;
    const fs::path out = tmpRoot() / "corrupt";
    auto r = process("--front " + q(fixture() / "front.png") + " --profile " + q(bad), out);
    expectRefused(r, out, 2, "CorruptImage", "garbage.png");
}

TEST(ProcessBadInput, CorruptAmbientFrame) {
    // The no-flash frames decode on a second thread while the pair is detected and fitted; a
    // frame whose header is sound but whose pixel data is not still fails the decode stage with
    // an input error naming it, and leaves no model file.
    const fs::path fx = tmpRoot() / "fixture-bad-ambient";
    fs::remove_all(fx);
    fs::create_directories(fx);
    for (const char* f : {"fixture.json", "front.png", "profile.png", "profile_ambient.png"})
        fs::copy_file(fixture() / f, fx / f);
    std::ifstream in(fixture() / "front_ambient.png", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    ASSERT_GT(bytes.size(), 20000u);
    for (std::size_t i = 2000; i < 12000; ++i) bytes[i] = char((i * 131) & 0xff);
    std::ofstream(fx / "front_ambient.png", std::ios::binary) << bytes;
    const fs::path out = tmpRoot() / "corrupt-ambient";
    auto r = process("--fixture " + q(fx), out);
    // Detection ran before the frame was found broken: its overlays show the reason too.
    expectRefused(r, out, 2, "CorruptImage", "front ambient photograph", kReportAndOverlays);
    EXPECT_EQ(readJson(out / "report.json")["error"]["stage"], "decode");
}

std::uint32_t crc32(const std::string& s) {
    std::uint32_t c = 0xffffffffu;
    for (unsigned char b : s) {
        c ^= b;
        for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return ~c;
}

std::string be32(std::uint32_t v) {
    return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)};
}

TEST(ProcessBadInput, HugeImageRefusedFromHeader) {
    // A PNG whose header says 20000×20000 (400 Mpx, above pipeline.max_input_pixels): refused
    // from the header, without decoding (the file has no pixel data at all).
    std::string ihdr = "IHDR" + be32(20000) + be32(20000) + std::string("\x08\x02\x00\x00\x00", 5);
    std::string png = "\x89PNG\r\n\x1a\n" + be32(13) + ihdr + be32(crc32(ihdr));
    const std::string iend = "IEND";
    png += be32(0) + iend + be32(crc32(iend));
    const fs::path big = tmpRoot() / "huge.png";
    std::ofstream(big, std::ios::binary) << png;
    const fs::path out = tmpRoot() / "huge";
    auto r = process("--front " + q(big) + " --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "TooLarge", "huge.png");
}

TEST(ProcessBadInput, SamePhotoTwice) {
    const fs::path out = tmpRoot() / "same";
    auto r = process(
        "--front " + q(fixture() / "front.png") + " --profile " + q(fixture() / "front.png"), out);
    expectRefused(r, out, 2, "SameImage", "same picture");
}

TEST(ProcessBadInput, ProfileGivenAsFront) {
    const fs::path out = tmpRoot() / "swapped";
    auto r = process(
        "--front " + q(fixture() / "profile.png") + " --profile " + q(fixture() / "front.png"),
        out);
    EXPECT_EQ(r.exit, 2) << r.out;
    EXPECT_NE(r.out.find("front camera"), std::string::npos) << r.out;
    EXPECT_EQ(listing(out), kReportAndOverlays);
    expectValidReport(out / "report.json");
}

TEST(ProcessBadInput, NotAFace) {
    // A textured, non-uniform picture without any face: concentric rings.
    core::Image8 img(800, 600, 3);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double r = std::hypot(x - 400.0, y - 300.0);
            const auto v = static_cast<std::uint8_t>(128 + 100 * std::sin(r / 9.0));
            img.at(x, y, 0) = v;
            img.at(x, y, 1) = static_cast<std::uint8_t>(255 - v);
            img.at(x, y, 2) = static_cast<std::uint8_t>((x * 255) / img.width);
        }
    const fs::path rings = tmpRoot() / "rings.png";
    ASSERT_TRUE(core::writeImage(rings.string(), img));
    const fs::path out = tmpRoot() / "noface";
    auto r = process("--front " + q(rings) + " --profile " + q(fixture() / "profile.png"), out);
    expectRefused(r, out, 2, "NoFace", "front camera", kReportAndOverlays);
}

TEST(ProcessBadInput, UsageErrors) {
    const fs::path out = tmpRoot() / "usage";
    auto r = process("--front " + q(fixture() / "front.png"), out);
    expectRefused(r, out, 2, "BadInput", "--profile");
    const fs::path out2 = tmpRoot() / "usage2";
    auto r2 = process("--fixture " + q(fixture()) + " --formats glb,fbx", out2);
    expectRefused(r2, out2, 2, "BadInput", "fbx");
}

TEST(PipelineSessionProcessor, ProcessesStoredSession) {
    namespace booth = headbooth::booth;
    const fs::path root = tmpRoot() / "sessions";
    booth::SessionStore store(root);
    auto bytes = [](const fs::path& p) {
        std::ifstream in(p, std::ios::binary);
        return std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), {});
    };
    std::vector<booth::RawFile> files{{"front.png", bytes(fixture() / "front.png")},
                                      {"profile.png", bytes(fixture() / "profile.png")}};
    json capture = {{"files",
                     {{{"name", "front.png"}, {"bytes", files[0].bytes.size()}},
                      {{"name", "profile.png"}, {"bytes", files[1].bytes.size()}}}},
                    {"images", {{"front", "front.png"}, {"profile", "profile.png"}}},
                    {"profile_side", "left"}};
    auto session = store.create(files, capture);
    ASSERT_TRUE(session) << session.error().message;

    auto cfg = headbooth::config::loadString("[pipeline.texture]\nsize = 512\n").config;
    auto proc = booth::PipelineSessionProcessor::create(cfg.pipeline);
    ASSERT_TRUE(proc) << proc.error().message;
    auto staging = store.beginOutput(*session);
    ASSERT_TRUE(staging);
    auto r = (*proc)->process(*session, *staging, {});
    ASSERT_TRUE(r) << r.error().code << ": " << r.error().message;
    EXPECT_TRUE(fs::exists(*staging / "head.glb"));
    expectValidReport(*staging / "report.json");
    EXPECT_EQ(readJson(*staging / "report.json")["session_id"], session->id);
    ASSERT_TRUE(store.publishOutput(*session, *staging));
    auto reopened = store.open(session->id);
    ASSERT_TRUE(reopened);
    EXPECT_EQ(reopened->state, booth::SessionState::Processed) << reopened->problem;

    // A capture.json naming a file the capture does not have fails with a report.
    json bad = capture;
    bad["images"]["profile"] = "missing.png";
    auto s2 = store.create(files, bad);
    ASSERT_TRUE(s2);
    auto st2 = store.beginOutput(*s2);
    ASSERT_TRUE(st2);
    auto r2 = (*proc)->process(*s2, *st2, {});
    ASSERT_FALSE(r2);
    EXPECT_EQ(r2.error().code, Errc::BadInput);
    EXPECT_NE(r2.error().message.find("missing.png"), std::string::npos);
    EXPECT_EQ(listing(*st2), std::set<std::string>{"report.json"});
    expectValidReport(*st2 / "report.json");
}

}  // namespace

TEST(Process, AtlasFollowsThePhotographsDetail) {
    // Photographs at 800×600 show the face at half the 1600×1200 fixture's detail: the atlas is
    // 1024² by default (docs/texture.md "Atlas size from the photographs"), the configured 2048²
    // with size_from_photos off.
    const fs::path fx = tmpRoot() / "fixture-800x600";
    auto g = sh(cli() + " fixtures synth --seed 2 --size 800x600 --out " + q(fx));
    ASSERT_EQ(g.exit, 0) << g.out;
    const fs::path fromPhotos = tmpRoot() / "atlas-from-photos.toml",
                   fixed = tmpRoot() / "atlas-fixed.toml";
    std::ofstream(fromPhotos) << "[pipeline.texture]\nsize = 2048\n";
    std::ofstream(fixed) << "[pipeline.texture]\nsize = 2048\nsize_from_photos = false\n";
    for (const auto& [config, edge] : {std::pair{fromPhotos, 1024}, std::pair{fixed, 2048}}) {
        const fs::path out = tmpRoot() / ("atlas-" + std::to_string(edge));
        auto r = sh(cli() + " --config " + q(config) + " process --fixture " + q(fx) +
                    " --formats glb --out " + q(out));
        ASSERT_EQ(r.exit, 0) << r.out;
        EXPECT_EQ(readJson(out / "report.json")["metrics"]["texture_size"].get<int>(), edge);
        for (const char* map : {"texture.png", "normal.png"}) {
            auto im = headbooth::pipeline::core::readImage((out / map).string());
            ASSERT_TRUE(im.ok()) << map;
            EXPECT_EQ(im->width, edge) << config << " " << map;
            EXPECT_EQ(im->height, edge) << config << " " << map;
        }
    }
}

TEST(Process, FitFollowsTheConfiguredScaleBounds) {
    // [pipeline.fit] min_scale / max_scale bound the global step: pinned to the template's size
    // (1.0 … 1.001), the step's landmark RMS is not the default run's. (Seed 1's head is scaled
    // by more than 5 % from the template on some axis, so a run that ignored the bounds would
    // give the same RMS.)
    const fs::path pinned = tmpRoot() / "fit-pinned-scale.toml";
    std::ofstream(pinned) << "[pipeline.texture]\nsize = 512\n[pipeline.fit]\nmin_scale = 1.0\n"
                             "max_scale = 1.001\n";
    auto globalRms = [](const json& rep) {
        for (const auto& s : rep["metrics"]["fit_steps"])
            if (s["step"] == "global") return s["landmark_rms_px"]["front"].get<double>();
        return -1.0;
    };
    const fs::path outDefault = tmpRoot() / "scale-default", outPinned = tmpRoot() / "scale-pinned";
    auto a = process("--fixture " + q(fixture()) + " --formats glb", outDefault);
    ASSERT_EQ(a.exit, 0) << a.out;
    auto b = sh(cli() + " --config " + q(pinned) + " process --fixture " + q(fixture()) +
                " --formats glb --out " + q(outPinned));
    ASSERT_EQ(b.exit, 0) << b.out;
    const double rmsDefault = globalRms(readJson(outDefault / "report.json")),
                 rmsPinned = globalRms(readJson(outPinned / "report.json"));
    ASSERT_GT(rmsDefault, 0);
    EXPECT_GT(std::abs(rmsPinned - rmsDefault), 0.05 * rmsDefault)
        << "the global step ignored pipeline.fit.min_scale / max_scale";
}

TEST(FitCommand, FollowsTheConfiguration) {
    // `headbooth fit` runs the steps [pipeline.fit] enables, as `process` does, and refuses a
    // broken configuration by name.
    // Both runs name a config file with a state directory of their own, so neither the host's
    // /etc/headbooth (a booth's settings) nor a stored rig or background plate takes part.
    const fs::path defaults = tmpRoot() / "fit-defaults.toml",
                   noLocal = tmpRoot() / "fit-no-local.toml";
    const std::string state = "[storage]\nstate_dir = \"" + (tmpRoot() / "fit-state").string() + "\"\n";
    std::ofstream(defaults) << state;
    std::ofstream(noLocal) << state << "[pipeline.fit]\nlocal_transforms = false\n";
    auto stepsOf = [](const fs::path& dir) {
        const json fit = readJson(dir / "fit.json");
        std::vector<std::string> names;
        for (const auto& s : fit["steps"]) names.push_back(s["step"]);
        return names;
    };
    const std::string pair =
        " fit --front " + q(fixture() / "front.png") + " --profile " + q(fixture() / "profile.png");
    const fs::path all = tmpRoot() / "fit-all", without = tmpRoot() / "fit-no-local";
    auto a = sh(cli() + " --config " + q(defaults) + pair + " --out " + q(all));
    ASSERT_EQ(a.exit, 0) << a.out;
    auto b = sh(cli() + " --config " + q(noLocal) + pair + " --out " + q(without));
    ASSERT_EQ(b.exit, 0) << b.out;
    EXPECT_EQ(stepsOf(all),
              (std::vector<std::string>{"template", "global", "local", "rbf", "contour"}));
    EXPECT_EQ(stepsOf(without), (std::vector<std::string>{"template", "global", "rbf", "contour"}));

    const fs::path broken = tmpRoot() / "fit-broken.toml";
    std::ofstream(broken) << "[pipeline.fit]\ncontour = maybe\n";
    auto c = sh(cli() + " --config " + q(broken) + pair + " --out " + q(tmpRoot() / "fit-broken"));
    EXPECT_EQ(c.exit, 2) << c.out;
    EXPECT_NE(c.out.find("BadConfig"), std::string::npos) << c.out;
    EXPECT_NE(c.out.find("fit-broken.toml"), std::string::npos) << c.out;
}
