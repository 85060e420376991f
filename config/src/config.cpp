// Root field table: the top-level sections, in the order of docs and dumps.
#include <filesystem>

#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<Config>& s) {
    s.section("cameras", &Config::cameras, "Cameras: one section per camera role.");
    s.section("gpio", &Config::gpio, "GPIO lines: capture button, flash trigger, status LED.");
    s.section("rig", &Config::rig, "Capture rig: exposure lock, flash timing, frame selection.");
    s.section("pipeline", &Config::pipeline, "The processing pipeline.");
    s.section("display", &Config::display, "The booth screen.");
    s.section("storage", &Config::storage, "Session storage and retention.");
    s.section("batch", &Config::batch, "`headbooth batch` reprocessing.");
    s.section("booth", &Config::booth, "The booth daemon.");
    s.section("logging", &Config::logging, "Log levels (see also HEADBOOTH_LOG).");
}

const SectionDesc& rootSchema() {
    static const SectionDesc root = [] {
        SectionDesc d;
        Schema<Config> s(d);
        describe(s);
        return d;
    }();
    return root;
}

}  // namespace headbooth::config::detail

namespace headbooth::config {

std::string derivedBackgroundDir(const StorageConfig& storage) {
    if (storage.stateDir.empty()) return {};
    return (std::filesystem::path(storage.stateDir) / "background").string();
}

std::string derivedRigFile(const StorageConfig& storage) {
    if (storage.stateDir.empty()) return {};
    return (std::filesystem::path(storage.stateDir) / "rig" / "rig.json").string();
}

}  // namespace headbooth::config
