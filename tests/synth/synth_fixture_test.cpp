// Integration tests of `headbooth fixtures synth` on the built-in template: the files of the
// fixture contract (docs/fixtures.md), determinism, consistency of the ground truth, and the
// refusal of bad arguments.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"
#include "headbooth_test/paths.h"
#include "headbooth_test/scratch.h"

using namespace headbooth::pipeline;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path& scratch() {
    static const headbooth::test::ScratchDir dir("headbooth-synth-");
    return dir.path();
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

json readJson(const fs::path& p) {
    return json::parse(slurp(p));
}

struct CliRun {
    int status = -1;
    std::string output;
};

// Runs the CLI with arguments (no shell quoting needed for our simple arguments).
CliRun cli(const std::string& args) {
    const char* exe = std::getenv("HEADBOOTH_CLI");
    const std::string bin = exe ? exe : (headbooth::test::binaryDir() / "bin/headbooth").string();
    const fs::path log = scratch() / "cli.log";
    const std::string cmd = bin + " " + args + " > " + log.string() + " 2>&1";
    CliRun r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.output = slurp(log);
    return r;
}

const synth::TemplateSource& source() {
    static const synth::TemplateSource s = [] {
        auto r = synth::builtinTemplateSource();
        if (!r) throw std::runtime_error(r.error().message);
        return std::move(r).value();
    }();
    return s;
}

// One small fixture per configuration, generated once for the whole binary.
const fs::path& smallFixture(const std::string& name, synth::FixtureOptions o) {
    static std::map<std::string, fs::path> made;
    auto it = made.find(name);
    if (it != made.end()) return it->second;
    const fs::path dir = scratch() / name;
    auto r = synth::writeFixture(source(), o, dir.string());
    if (!r) throw std::runtime_error(r.error().message);
    return made.emplace(name, dir).first->second;
}

synth::FixtureOptions smallOptions(std::uint64_t seed) {
    synth::FixtureOptions o;
    o.seed = seed;
    o.width = 480;
    o.height = 360;
    o.textureSize = 1024;
    return o;
}

Eigen::Vector2d xy(const json& j) {
    return {j[0].get<double>(), j[1].get<double>()};
}

double meanLuma(const core::Image8& img) {
    double s = 0;
    for (auto v : img.data) s += v;
    return s / static_cast<double>(img.data.size());
}

class SynthCli : public ::testing::Test {};

}  // namespace

TEST_F(SynthCli, Seed1WritesEverythingTheContractLists) {
    const fs::path dir = scratch() / "cli-seed1";
    const CliRun r = cli("fixtures synth --seed 1 --out " + dir.string());
    ASSERT_EQ(r.status, 0) << r.output;
    for (const char* f :
         {"front.png", "profile.png", "front_ambient.png", "profile_ambient.png", "fixture.json",
          "gt/mesh.glb", "gt/texture.png", "gt/silhouette_front.png", "gt/silhouette_profile.png",
          "sequence/front/manifest.json", "sequence/profile/manifest.json"})
        EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
    EXPECT_FALSE(fs::exists(dir / "profile_alt.png"));

    const json fx = readJson(dir / "fixture.json");
    EXPECT_EQ(fx["format"], "headbooth-fixture/1");
    EXPECT_EQ(fx["seed"], 1);
    EXPECT_EQ(fx["width"], 1600);
    EXPECT_EQ(fx["height"], 1200);
    EXPECT_EQ(fx["camera"], "ortho");
    EXPECT_EQ(fx["profile_side"], "left");
    for (const char* k : {"front", "profile", "front_ambient", "profile_ambient"}) {
        ASSERT_TRUE(fx["images"].contains(k)) << k;
        auto img = core::readImage((dir / fx["images"][k].get<std::string>()).string());
        ASSERT_TRUE(img.ok()) << k;
        EXPECT_EQ(img->width, 1600);
        EXPECT_EQ(img->height, 1200);
    }
    for (const char* k : {"front", "profile"}) {
        auto v = core::viewFromJson(fx["views"][k]);
        ASSERT_TRUE(v.ok()) << k;
        EXPECT_EQ(v->projection, core::Projection::Orthographic);
    }
    ASSERT_EQ(fx["landmarks"]["front"].size(), 68u);
    for (const char* n :
         {"vertex", "glabella", "nasion", "pronasale", "subnasale", "labrale_superius", "stomion",
          "labrale_inferius", "pogonion", "menton", "opisthocranion", "tragus_left"})
        EXPECT_TRUE(fx["landmarks"]["profile"].contains(n)) << n;
    EXPECT_FALSE(fx["landmarks"]["profile"].contains("tragus_right"));
    // The head fills ~60–70 % of the image height (vertex–menton in the profile).
    const double hh = fx["head_height_px"].get<double>();
    EXPECT_GT(hh, 0.55 * 1200);
    EXPECT_LT(hh, 0.72 * 1200);
    const double fh = fx["face_height_px"].get<double>();
    EXPECT_GT(fh, 0.25 * hh);
    EXPECT_LT(fh, 0.7 * hh);
    for (const char* k : {"mesh", "texture", "silhouette_front", "silhouette_profile"})
        EXPECT_TRUE(fs::is_regular_file(dir / fx["ground_truth"][k].get<std::string>())) << k;
    EXPECT_TRUE(fx["lighting"].contains("front"));
    EXPECT_NE(fx["lighting"]["front"]["flash"], fx["lighting"]["profile"]["flash"]);

    auto tex = core::readImage((dir / "gt/texture.png").string());
    ASSERT_TRUE(tex.ok());
    EXPECT_EQ(tex->width, 2048);
    EXPECT_EQ(tex->height, 2048);
    auto glb = exporter::readGlb((dir / "gt/mesh.glb").string());
    ASSERT_TRUE(glb.ok()) << glb.error().message;
    EXPECT_EQ(glb->mesh.vertexCount(), source().mesh.vertexCount());
    EXPECT_FALSE(glb->texture.empty());

    // Rerunning with the same seed is byte-identical, file by file.
    const fs::path again = scratch() / "cli-seed1-again";
    ASSERT_EQ(cli("fixtures synth --seed 1 --out " + again.string()).status, 0);
    std::size_t compared = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        if (!e.is_regular_file()) continue;
        const fs::path rel = fs::relative(e.path(), dir);
        ASSERT_TRUE(fs::exists(again / rel)) << rel;
        EXPECT_TRUE(slurp(e.path()) == slurp(again / rel)) << rel << " differs";
        ++compared;
    }
    EXPECT_GE(compared, 20u);
}

TEST_F(SynthCli, BadArgumentsAreRefusedWithExit2) {
    const fs::path dir = scratch() / "bad";
    CliRun r = cli("fixtures synth --seed 1 --size 200x1200 --out " + dir.string());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("at least 256"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "fixture.json"));
    r = cli("fixtures synth --size 1600by1200 --out " + dir.string());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("WIDTHxHEIGHT"), std::string::npos) << r.output;
    EXPECT_EQ(cli("fixtures synth --jpeg-quality 0 --out " + dir.string()).status, 2);
    EXPECT_EQ(cli("fixtures synth --jpeg-quality 101 --out " + dir.string()).status, 2);
    EXPECT_EQ(cli("fixtures synth --camera fisheye --out " + dir.string()).status, 2);
    EXPECT_EQ(cli("fixtures synth --profile-side up --out " + dir.string()).status, 2);
    EXPECT_EQ(cli("fixtures synth --seed 1").status, 2);  // --out is required

    fs::create_directories(dir);
    std::ofstream(dir / "keep.txt") << "operator file";
    r = cli("fixtures synth --seed 3 --size 320x256 --out " + dir.string());
    EXPECT_EQ(r.status, 2);
    EXPECT_NE(r.output.find("not empty"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "fixture.json"));
    r = cli("fixtures synth --seed 3 --size 320x256 --force --out " + dir.string());
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_TRUE(fs::exists(dir / "fixture.json"));
    EXPECT_TRUE(fs::exists(dir / "keep.txt"));
}

TEST(SynthFixture, DifferentSeedsGiveDifferentPeople) {
    const fs::path& a = smallFixture("s1", smallOptions(1));
    const fs::path& b = smallFixture("s2", smallOptions(2));
    EXPECT_NE(slurp(a / "front.png"), slurp(b / "front.png"));
    EXPECT_NE(slurp(a / "gt/texture.png"), slurp(b / "gt/texture.png"));
    auto ma = exporter::readGlb((a / "gt/mesh.glb").string(), {1000.0, false});
    auto mb = exporter::readGlb((b / "gt/mesh.glb").string(), {1000.0, false});
    ASSERT_TRUE(ma.ok() && mb.ok());
    ASSERT_EQ(ma->mesh.vertexCount(), mb->mesh.vertexCount());
    double maxMove = 0;
    for (std::size_t i = 0; i < ma->mesh.vertexCount(); ++i)
        maxMove = std::max<double>(maxMove, (ma->mesh.positions[i] - mb->mesh.positions[i]).norm());
    EXPECT_GT(maxMove, 2.0);  // mm: a different head shape, not just another texture
    const json fa = readJson(a / "fixture.json"), fb = readJson(b / "fixture.json");
    EXPECT_NE(fa["landmarks"]["front"], fb["landmarks"]["front"]);
}

TEST(SynthFixture, GroundTruthLandmarksProjectConsistently) {
    synth::FixtureOptions o = smallOptions(4);
    o.bothProfiles = true;
    o.camera = core::Projection::Pinhole;
    const fs::path& dir = smallFixture("pinhole-both", o);
    const json fx = readJson(dir / "fixture.json");
    EXPECT_EQ(fx["camera"], "pinhole");
    auto glb = exporter::readGlb((dir / "gt/mesh.glb").string(), {1000.0, false});
    ASSERT_TRUE(glb.ok());
    const core::Mesh& mesh = glb->mesh;
    const synth::TemplateSource& src = source();
    for (const char* name : {"front", "profile", "profile_alt"}) {
        auto view = core::viewFromJson(fx["views"][name]);
        ASSERT_TRUE(view.ok()) << name;
        EXPECT_EQ(view->projection, core::Projection::Pinhole);
        auto sil =
            core::readImage((dir / ("gt/silhouette_" + std::string(name) + ".png")).string(), true);
        ASSERT_TRUE(sil.ok()) << name;
        auto inside = [&](const Eigen::Vector2d& p) {
            const int x = static_cast<int>(std::lround(p.x())),
                      y = static_cast<int>(std::lround(p.y()));
            return x >= 0 && y >= 0 && x < sil->width && y < sil->height && sil->at(x, y) == 255;
        };
        auto nearEdge = [&](const Eigen::Vector2d& p, int r) {
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx)
                    if (!inside(p + Eigen::Vector2d(dx, dy))) return true;
            return false;
        };
        if (std::string(name) == "front") {
            const json& lm = fx["landmarks"]["front"];
            for (int k = 0; k < 68; ++k) {
                const Eigen::Vector2d p = xy(lm[k]);
                const Eigen::Vector2d q = view->project(
                    mesh.positions[static_cast<std::size_t>(src.front[static_cast<std::size_t>(k)])]
                        .cast<double>());
                EXPECT_LT((p - q).norm(), 0.05) << "front " << k;
                if (k >= 17) {
                    EXPECT_TRUE(inside(p)) << "front " << k << " outside the silhouette";
                }
            }
            const double fh = (xy(lm[27]) - xy(lm[8])).norm();
            EXPECT_NEAR(fx["face_height_px"].get<double>(), fh, 1e-9);
        } else {
            const json& lm = fx["landmarks"][name];
            for (const auto& [key, value] : lm.items()) {
                const Eigen::Vector2d q = view->project(
                    mesh.positions[static_cast<std::size_t>(src.named.at(key))].cast<double>());
                EXPECT_LT((xy(value) - q).norm(), 0.05) << name << " " << key;
            }
            // Points on the face outline lie on the silhouette boundary.
            for (const char* k : {"pronasale", "vertex", "menton"})
                EXPECT_TRUE(nearEdge(xy(lm[k]), 3)) << name << " " << k;
            // The left profile (camera on +X) sees the nose towards image-left.
            const bool left = std::string(name) == "profile";
            EXPECT_EQ(lm.contains("tragus_left"), left);
            EXPECT_EQ(xy(lm["pronasale"]).x() < xy(lm["opisthocranion"]).x(), left) << name;
        }
    }
}

TEST(SynthFixture, SequencesHaveOneFlashFrameInsideEveryExposure) {
    synth::FixtureOptions o = smallOptions(5);
    o.bothProfiles = true;
    o.jpegQuality = 85;
    const fs::path& dir = smallFixture("jpeg-both", o);
    const json fx = readJson(dir / "fixture.json");
    EXPECT_EQ(fx["images"]["front"], "front.jpg");
    EXPECT_EQ(fx["images"]["profile_alt"], "profile_alt.jpg");
    EXPECT_TRUE(fs::exists(dir / "front_ambient.jpg"));
    EXPECT_TRUE(fs::exists(dir / "gt/silhouette_profile_alt.png"));
    const long flashAt = fx["lighting"]["flash_time_us"].get<long>();
    for (const char* cam : {"front", "profile", "profile_alt"}) {
        const json m = readJson(dir / "sequence" / cam / "manifest.json");
        EXPECT_EQ(m["format"], "headbooth-sequence/1");
        EXPECT_EQ(m["camera"], cam);
        EXPECT_EQ(m["width"], 480);
        int flashes = 0;
        long prev = -1;
        double ambientMean = 0, flashMean = 0;
        int ambientCount = 0;
        for (const json& f : m["frames"]) {
            const long ts = f["timestamp_us"].get<long>();
            EXPECT_GT(ts, prev);
            prev = ts;
            auto img =
                core::readImage((dir / "sequence" / cam / f["file"].get<std::string>()).string());
            ASSERT_TRUE(img.ok()) << f["file"];
            EXPECT_EQ(img->width, 480);
            if (f["flash"].get<bool>()) {
                ++flashes;
                EXPECT_LE(ts, flashAt);
                EXPECT_GE(ts + f["exposure_us"].get<long>(), flashAt) << cam;
                flashMean = meanLuma(*img);
            } else {
                EXPECT_FALSE(ts <= flashAt && flashAt <= ts + f["exposure_us"].get<long>());
                ambientMean += meanLuma(*img);
                ++ambientCount;
            }
        }
        EXPECT_EQ(flashes, 1) << cam;
        EXPECT_GE(ambientCount, 3);
        EXPECT_GT(flashMean, 1.3 * ambientMean / ambientCount) << cam << ": no flash jump";
    }
}
