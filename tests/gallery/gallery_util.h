#pragma once
// Helpers of the gallery tests: the CLI, one small synthetic fixture per build tree, images.
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "../export/test_util.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth_test/paths.h"

namespace gallery_test {

namespace fs = std::filesystem;
namespace core = headbooth::pipeline::core;
using headbooth::test::run;
using headbooth::test::scratchDir;

inline std::string cli() {
    const char* e = std::getenv("HEADBOOTH_CLI");
    return std::string("'") + (e ? e : (headbooth::test::binaryDir() / "bin/headbooth").string()) + "'";
}

inline std::string quoted(const fs::path& p) {
    return "'" + p.string() + "'";
}

/// An 800×600 fixture of seed 1 (profile side left), made once per build tree: generated into a
/// private folder and renamed into place, so parallel test processes never see half of one.
inline const fs::path& smallFixture() {
    static const fs::path dir = [] {
        const fs::path d = headbooth::test::binaryDir() / "tests/gallery/fixture-800x600-s1";
        if (fs::exists(d / "fixture.json")) return d;
        const fs::path mine = d.string() + ".part-" + std::to_string(::getpid());
        fs::remove_all(mine);
        const auto r = run(cli() + " fixtures synth --seed 1 --size 800x600 --out " + quoted(mine));
        if (r.status != 0) throw std::runtime_error("fixtures synth: " + r.output);
        std::error_code ec;
        fs::rename(mine, d, ec);
        if (ec) fs::remove_all(mine);  // another process was first
        return d;
    }();
    return dir;
}

/// The pixel (x, y) of an RGB image file.
inline std::array<int, 3> pixel(const fs::path& file, int x, int y) {
    auto img = core::readImage(file.string());
    if (!img) return {-1, -1, -1};
    return {img->at(x, y, 0), img->at(x, y, 1), img->at(x, y, 2)};
}

/// The overlay says "failed": a red caption band above the photo, so it is taller than it.
inline void expectFailureOverlay(const fs::path& overlay, const core::Image8& photo) {
    ASSERT_TRUE(fs::exists(overlay)) << overlay;
    auto img = core::readImage(overlay.string());
    ASSERT_TRUE(img) << overlay;
    EXPECT_EQ(img->width, photo.width);
    EXPECT_GT(img->height, photo.height + 20) << "no caption band: " << overlay;
    const auto p = pixel(overlay, 2, 2);
    EXPECT_GT(p[0], 140) << overlay << ": caption band not red";
    EXPECT_LT(p[1], 80) << overlay;
    EXPECT_LT(p[2], 80) << overlay;
}

}  // namespace gallery_test
