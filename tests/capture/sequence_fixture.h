#pragma once
// Writes small recorded sequences (docs/architecture.md §12.2 "Recorded sequence") for the capture
// tests: DIR/sequence/<camera>/manifest.json + frames/NNN.png, ambient frames dim, one flash frame
// bright.

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "headbooth/pipeline/core/image.h"

namespace headbooth::capture::test {

struct SequenceSpec {
    int width = 64, height = 48;
    int frames = 6;
    int flashIndex = 4;  ///< -1: no flash frame
    std::int64_t intervalUs = 33333;
    std::int64_t exposureUs = 8000;
    std::int64_t clockOffsetUs = 0;  ///< recorded timestamps i * intervalUs + clockOffsetUs
};

/// Frame i of an ambient run has grey level 40 + 2i (so tests can tell which one came); the flash
/// frame is 200.
inline std::string writeSequence(const std::filesystem::path& root, const std::string& camera,
                                 const SequenceSpec& s = {}) {
    namespace fs = std::filesystem;
    const fs::path dir = root / "sequence" / camera;
    fs::create_directories(dir / "frames");
    nlohmann::json frames = nlohmann::json::array();
    for (int i = 0; i < s.frames; ++i) {
        const bool flash = i == s.flashIndex;
        pipeline::core::Image8 img(s.width, s.height, 3,
                                   static_cast<std::uint8_t>(flash ? 200 : 40 + 2 * i));
        char name[32];
        std::snprintf(name, sizeof name, "frames/%03d.png", i);
        auto r = pipeline::core::writeImage((dir / name).string(), img);
        if (!r) throw std::runtime_error(r.error().message);
        frames.push_back({{"file", name},
                          {"timestamp_us", i * s.intervalUs + s.clockOffsetUs},
                          {"exposure_us", s.exposureUs},
                          {"flash", flash}});
    }
    nlohmann::json m{{"format", "headbooth-sequence/1"},
                     {"camera", camera},
                     {"width", s.width},
                     {"height", s.height},
                     {"frame_interval_us", s.intervalUs},
                     {"frames", frames}};
    std::ofstream(dir / "manifest.json") << m.dump(2);
    return dir.string();
}

inline std::filesystem::path tempDir(const std::string& name) {
    auto p = std::filesystem::temp_directory_path() /
             ("hb-capture-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p;
}

}  // namespace headbooth::capture::test
