// core::normalMapFromAlbedo (the renderer's map for models without one) and core::normalMapRow.
#include <cmath>

#include <gtest/gtest.h>

#include "headbooth/pipeline/core/normal_map.h"

using namespace headbooth::pipeline::core;

TEST(NormalMapFromAlbedo, FlatIsStraightUp) {
    const Image8 flat(9, 5, 3, 77);
    const Image8 n = normalMapFromAlbedo(flat);
    ASSERT_EQ(n.width, 9);
    ASSERT_EQ(n.height, 5);
    ASSERT_EQ(n.channels, 3);
    for (int y = 0; y < 5; ++y)
        for (int x = 0; x < 9; ++x) {
            EXPECT_EQ(n.at(x, y, 0), 128);
            EXPECT_EQ(n.at(x, y, 1), 128);
            EXPECT_EQ(n.at(x, y, 2), 255);
        }
}

TEST(NormalMapFromAlbedo, RampsTiltAgainstTheirSlopeAndTheEdgesUseTheirOwnHeight) {
    // Grey rising by 20 per texel in x: dx = 20 · 0.01 = 0.2, n = (-0.2, 0, 1) / |.|, on every
    // texel but the last column (no +u neighbour: flat). Widths 6 and 7 cover the four-lane loop
    // and the scalar tail.
    for (int w : {6, 7}) {
        Image8 ramp(w, 4, 3);
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c) ramp.at(x, y, c) = static_cast<std::uint8_t>(20 * x);
        const Image8 n = normalMapFromAlbedo(ramp);
        const double inv = 1.0 / std::sqrt(1.04);
        for (int x = 0; x + 1 < w; ++x) {
            EXPECT_EQ(n.at(x, 2, 0), static_cast<int>((-0.2 * inv + 1) * 127.5 + 0.5)) << x;
            EXPECT_EQ(n.at(x, 2, 1), 128) << x;
            EXPECT_EQ(n.at(x, 2, 2), static_cast<int>((inv + 1) * 127.5 + 0.5)) << x;
        }
        EXPECT_EQ(n.at(w - 1, 2, 0), 128);
    }
    // Grey rising downwards (row y = 30 · y): the +v neighbour is the row above, lower by 30,
    // so dy = -0.3 and the normal leans towards +v; the first row has no row above (flat).
    Image8 down(5, 4, 1);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 5; ++x) down.at(x, y) = static_cast<std::uint8_t>(30 * y);
    const Image8 n = normalMapFromAlbedo(down);
    EXPECT_EQ(n.at(2, 0, 1), 128);
    EXPECT_EQ(n.at(2, 2, 1), static_cast<int>((0.3 / std::sqrt(1.09) + 1) * 127.5 + 0.5));
    EXPECT_EQ(n.at(2, 2, 0), 128);
}

TEST(NormalMapFromAlbedo, HeightScaleScalesTheSlope) {
    Image8 ramp(5, 3, 3);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 5; ++x)
            for (int c = 0; c < 3; ++c) ramp.at(x, y, c) = static_cast<std::uint8_t>(10 * x);
    // 10 per texel × 0.02 = the 20 per texel × 0.01 of the ramp above.
    const Image8 n = normalMapFromAlbedo(ramp, 0.02f);
    EXPECT_EQ(n.at(1, 1, 0), static_cast<int>((-0.2 / std::sqrt(1.04) + 1) * 127.5 + 0.5));
}
