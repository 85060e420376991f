// The configuration hash of report.json and the batch runner: the [pipeline] tables and the
// calibration files they name.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "headbooth/config/config.h"
#include "headbooth/fnv1a.h"
#include "headbooth/pipeline/detect/background_plate.h"
#include "headbooth/pipeline/pipeline.h"

namespace headbooth::pipeline {

namespace fs = std::filesystem;

std::string pipelineConfigHash(const config::PipelineConfig& pipeline) {
    config::Config only;
    only.pipeline = pipeline;
    std::string dump = config::dump(only);
    // Keep only the [pipeline...] tables, so that the hash depends on nothing else.
    std::string kept;
    bool in = false;
    std::size_t pos = 0;
    while (pos < dump.size()) {
        std::size_t end = dump.find('\n', pos);
        if (end == std::string::npos) end = dump.size();
        const std::string line = dump.substr(pos, end - pos);
        if (!line.empty() && line[0] == '[')
            in = line.rfind("[pipeline]", 0) == 0 || line.rfind("[pipeline.", 0) == 0;
        if (in) kept += line + "\n";
        pos = end + 1;
    }
    // What the operator calibrated changes the results as much as a key does: the stored rig
    // and background plates are hashed with the config, so the nightly batch redoes the
    // sessions after a recalibration (`headbooth calibrate rig|background`).
    auto addFile = [&kept](const std::string& path) {
        std::error_code ec;
        if (path.empty() || !fs::is_regular_file(path, ec)) return;
        std::ifstream in(path, std::ios::binary);
        kept += "\n# calibration file " + fs::path(path).filename().string() + "\n";
        kept.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    };
    if (pipeline.fit.useRig) addFile(pipeline.fit.rigFile);
    if (!pipeline.detect.backgroundDir.empty())
        for (const char* camera : {"front", "profile", "profile_alt"})
            addFile(detect::platePath(pipeline.detect.backgroundDir, camera));
    return hex16(fnv1a(kept));
}

}  // namespace headbooth::pipeline
