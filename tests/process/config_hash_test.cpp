// pipeline::pipelineConfigHash: the hash batch compares to decide whether a stored result is
// current. It must follow the config keys and the calibration files they name (rig, background
// plates).
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "headbooth/config/config.h"
#include "headbooth/pipeline/pipeline.h"

namespace {

namespace fs = std::filesystem;
using headbooth::config::PipelineConfig;
using headbooth::pipeline::pipelineConfigHash;

struct TempDir {
    fs::path path =
        fs::temp_directory_path() / ("headbooth-config-hash-" + std::to_string(getpid()));
    TempDir() { fs::create_directories(path); }
    ~TempDir() { fs::remove_all(path); }
};

void write(const fs::path& p, const std::string& bytes) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
}

TEST(ConfigHash, FollowsKeysAndIsStable) {
    PipelineConfig a;
    const std::string h = pipelineConfigHash(a);
    EXPECT_EQ(h.size(), 16u);
    EXPECT_EQ(h, pipelineConfigHash(a));
    PipelineConfig b = a;
    b.texture.size = a.texture.size / 2;
    EXPECT_NE(pipelineConfigHash(b), h);
}

TEST(ConfigHash, ChangesWhenTheRigIsRecalibrated) {
    TempDir t;
    PipelineConfig c;
    c.fit.rigFile = (t.path / "rig" / "rig.json").string();
    const std::string none = pipelineConfigHash(c);  // no rig stored: orthographic
    PipelineConfig off = c;
    off.fit.useRig = false;
    const std::string offNone = pipelineConfigHash(off);
    write(c.fit.rigFile, R"({"format": "rig-1", "baseline_mm": 1400})");
    const std::string first = pipelineConfigHash(c);
    EXPECT_NE(first, none);
    write(c.fit.rigFile, R"({"format": "rig-1", "baseline_mm": 1401})");
    EXPECT_NE(pipelineConfigHash(c), first);
    EXPECT_EQ(pipelineConfigHash(off), offNone);  // a rig that is not used does not count
}

TEST(ConfigHash, ChangesWhenABackgroundPlateIsRetaken) {
    TempDir t;
    PipelineConfig c;
    c.detect.backgroundDir = (t.path / "background").string();
    const std::string none = pipelineConfigHash(c);
    write(t.path / "background" / "front.png", "plate one");
    const std::string first = pipelineConfigHash(c);
    EXPECT_NE(first, none);
    write(t.path / "background" / "front.png", "plate two");
    EXPECT_NE(pipelineConfigHash(c), first);
    write(t.path / "background" / "notes.txt", "not a plate");
    const std::string withNotes = pipelineConfigHash(c);
    fs::remove(t.path / "background" / "notes.txt");
    EXPECT_EQ(withNotes, pipelineConfigHash(c));  // only the plates the detector reads
}

}  // namespace
