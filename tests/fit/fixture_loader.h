#pragma once
// Test helper: a synthetic fixture (generated once per process into a temp dir) read back as
// registration::Observations, with its ground-truth views and mesh.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "headbooth/fnv1a.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/core/view_json.h"
#include "headbooth/pipeline/detect/detect.h"
#include "headbooth/pipeline/export/gltf.h"
#include "headbooth/pipeline/model/head_template.h"
#include "headbooth/pipeline/register/observations.h"
#include "headbooth/pipeline/synth/fixture.h"
#include "headbooth/pipeline/synth/template_source.h"

namespace headbooth::testing {

struct LoadedFixture {
    std::filesystem::path dir;
    nlohmann::json json;
    pipeline::registration::Observations obs;
    pipeline::core::View frontGt, profileGt;
    pipeline::core::Mesh gtMesh;
};

/// FNV-1a hash of the built-in template's landmark bindings: fixture landmarks are the template's
/// landmarks projected, so a cached fixture from another template revision must not be reused.
inline std::string templateKey() {
    const auto& t = pipeline::model::builtinTemplate();
    std::uint64_t h = kFnv1aBasis;
    auto mix = [&](std::int64_t v) {
        char bytes[8];
        for (int b = 0; b < 8; ++b) bytes[b] = static_cast<char>((v >> (8 * b)) & 0xff);
        h = fnv1a(std::string_view(bytes, 8), h);
    };
    mix(static_cast<std::int64_t>(t.mesh.positions.size()));
    for (const auto& f : t.front) mix(f.vertex);
    for (const auto& [name, v] : t.profile) mix(v);
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
    return std::string(buf).substr(0, 8);
}

/// Where generated fixtures are cached: the build tree's tests/fit/ ($HEADBOOTH_BINARY_DIR, set by
/// CTest), so a new build tree regenerates them; the temp directory otherwise (benchmarks).
inline std::filesystem::path cacheRoot() {
    const char* b = std::getenv("HEADBOOTH_BINARY_DIR");
    return b && *b ? std::filesystem::path(b) / "tests/fit"
                   : std::filesystem::temp_directory_path() / "headbooth-fit-cache";
}

/// ctest runs test processes in parallel: each generates into a private directory and renames
/// it into place, so a process sees either no fixture or a complete one; the loser of a race
/// drops its copy.
inline std::filesystem::path privateDir(const std::filesystem::path& dir) {
    const std::filesystem::path mine = dir.string() + ".tmp-" + std::to_string(::getpid());
    std::filesystem::remove_all(mine);
    std::filesystem::create_directories(mine);
    return mine;
}
inline void publish(const std::filesystem::path& mine, const std::filesystem::path& dir,
                    const std::string& marker) {
    std::error_code ec;
    std::filesystem::rename(mine, dir, ec);  // fails when another process got there first
    if (ec) std::filesystem::remove_all(mine);
    if (!std::filesystem::exists(dir / marker))
        throw std::runtime_error(dir.string() + ": no " + marker + " after generating it");
}

/// Image size and camera pitch of a fixture, when not the defaults (1600×1200, level).
struct FixtureShape {
    int width = 1600, height = 1200;
    double pitchDeg = 0;
};

inline LoadedFixture loadFixture(std::uint64_t seed,
                                 pipeline::core::Projection camera =
                                     pipeline::core::Projection::Orthographic,
                                 const FixtureShape& shape = {}) {
    namespace fs = std::filesystem;
    using namespace headbooth::pipeline;
    std::string name = "fitfx-" + std::to_string(seed) + "-" + core::toString(camera) + "-";
    if (shape.width != 1600 || shape.height != 1200 || shape.pitchDeg != 0)
        name += std::to_string(shape.width) + "x" + std::to_string(shape.height) + "p" +
                std::to_string(static_cast<int>(std::lround(shape.pitchDeg))) + "-";
    const fs::path dir = cacheRoot() / (name + templateKey());
    if (!fs::exists(dir / "fixture.json")) {
        static auto source = synth::builtinTemplateSource();
        synth::FixtureOptions o;
        o.seed = seed;
        o.camera = camera;
        o.width = shape.width;
        o.height = shape.height;
        o.cameraPitchDeg = shape.pitchDeg;
        o.force = true;
        const fs::path mine = privateDir(dir);
        auto r = synth::writeFixture(source.value(), o, mine.string());
        if (!r) throw std::runtime_error(r.error().message);
        publish(mine, dir, "fixture.json");
    }
    LoadedFixture f;
    f.dir = dir;
    f.json = nlohmann::json::parse(std::ifstream(dir / "fixture.json"));
    f.frontGt = core::viewFromJson(f.json["views"]["front"]).value();
    f.profileGt = core::viewFromJson(f.json["views"]["profile"]).value();
    auto& o = f.obs;
    o.frontWidth = o.profileWidth = f.json["width"];
    o.frontHeight = o.profileHeight = f.json["height"];
    for (int i = 0; i < 68; ++i)
        o.front[i] = Eigen::Vector2d(f.json["landmarks"]["front"][i][0].get<double>(),
                                     f.json["landmarks"]["front"][i][1].get<double>());
    for (auto& [k, v] : f.json["landmarks"]["profile"].items())
        o.profile[k] = Eigen::Vector2d(v[0].get<double>(), v[1].get<double>());
    o.frontMask =
        core::readImage(
            (dir / f.json["ground_truth"]["silhouette_front"].get<std::string>()).string(), true)
            .value();
    o.profileMask =
        core::readImage(
            (dir / f.json["ground_truth"]["silhouette_profile"].get<std::string>()).string(), true)
            .value();
    o.side = f.json["profile_side"] == "right" ? core::ProfileSide::Right : core::ProfileSide::Left;
    if (camera == core::Projection::Orthographic) {
        o.frontPxPerMm = f.frontGt.scale;
        o.profilePxPerMm = f.profileGt.scale;
    }
    auto glb = exporter::readGlb((dir / "gt/mesh.glb").string());
    if (glb) f.gtMesh = glb->mesh;
    return f;
}

/// The detector on the fixture's front.png / profile.png, told the profile side.
inline Result<pipeline::detect::DetectionResult> detectFixture(const LoadedFixture& fx) {
    auto front = pipeline::core::readImage((fx.dir / "front.png").string()).value();
    auto profile = pipeline::core::readImage((fx.dir / "profile.png").string()).value();
    pipeline::detect::DetectInput in;
    in.front = &front;
    in.profile = &profile;
    pipeline::detect::DetectParams dp;
    dp.profileSide = fx.obs.side;
    return pipeline::detect::detect(in, dp);
}

}  // namespace headbooth::testing
