// report.json's texture figures and the TextureFilled warning (pipeline/src/pipeline/report.cpp):
// a head whose texture is more than kBlankFilledWarnFraction blank-filled is reported with a
// warning naming the share (and the share the photographs' frames cropped, when that is most of
// it); below the limit there is none.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pipeline_internal.h"

namespace {

using headbooth::pipeline::detail::addTextureMetrics;
using headbooth::pipeline::detail::kBlankFilledWarnFraction;
using json = nlohmann::json;

json warningsFor(double blank, json* metrics = nullptr, double beyondFrame = 0) {
    headbooth::pipeline::texture::TextureResult tex;
    tex.metrics.coveredTexels = 1000;
    tex.metrics.blankTexels = static_cast<std::size_t>(blank * 1000 + 0.5);
    tex.metrics.blankFraction = blank;
    tex.metrics.blankBeyondFrameTexels = static_cast<std::size_t>(beyondFrame * 1000 + 0.5);
    tex.metrics.blankBeyondFrameFraction = beyondFrame;
    json m = json::object(), w = json::array();
    addTextureMetrics(tex, m, w);
    if (metrics) *metrics = m;
    return w;
}

}  // namespace

TEST(TextureWarning, MostlyFilledTextureIsReported) {
    json m;
    const json w = warningsFor(0.27, &m);
    EXPECT_DOUBLE_EQ(m["blank_fraction"].get<double>(), 0.27);
    ASSERT_EQ(w.size(), 1u) << w.dump();
    EXPECT_EQ(w[0]["code"], "TextureFilled");
    EXPECT_EQ(w[0]["stage"], "texture");
    const std::string msg = w[0]["message"];
    EXPECT_NE(msg.find("27.0 %"), std::string::npos) << msg;
    EXPECT_NE(msg.find("limit 15.0 %"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("frames"), std::string::npos) << msg;  // the frames cropped nothing
    EXPECT_DOUBLE_EQ(m["blank_beyond_frame_fraction"].get<double>(), 0.0);
}

TEST(TextureWarning, BlankMostlyCroppedByTheFramesSaysSo) {
    json m;
    const json w = warningsFor(0.27, &m, 0.16);
    EXPECT_DOUBLE_EQ(m["blank_beyond_frame_fraction"].get<double>(), 0.16);
    ASSERT_EQ(w.size(), 1u) << w.dump();
    const std::string msg = w[0]["message"];
    EXPECT_NE(msg.find("16.0 % lies outside the photographs' frames"), std::string::npos) << msg;
    // Under half of the blank: the framing is not the main cause and goes unmentioned.
    const std::string minor = warningsFor(0.27, nullptr, 0.10)[0]["message"];
    EXPECT_EQ(minor.find("frames"), std::string::npos) << minor;
}

TEST(TextureWarning, NoWarningUpToTheLimit) {
    EXPECT_DOUBLE_EQ(kBlankFilledWarnFraction, 0.15);  // docs/report.md states this limit
    EXPECT_TRUE(warningsFor(0.086).empty());           // a synthetic person's share
    EXPECT_TRUE(warningsFor(kBlankFilledWarnFraction).empty());
    EXPECT_EQ(warningsFor(kBlankFilledWarnFraction + 0.001).size(), 1u);
}
