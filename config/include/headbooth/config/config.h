#pragma once
// The headbooth configuration: one typed struct per subsystem, loaded from TOML files.
//
//   auto loaded = headbooth::config::load();          // /etc/headbooth (+ conf.d/*.toml)
//   auto loaded = headbooth::config::load("my.toml"); // exactly that file
//   const Config& cfg = loaded.config;                 // cfg.rig.flashPulse, cfg.cameras.front...
//
// Every problem in every file is collected and thrown as one ConfigError; nothing is returned
// half-loaded. Keys, defaults and ranges: docs/config.md (generated from the field tables in
// config/src/*.cpp).

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "headbooth/config/batch.h"
#include "headbooth/config/booth.h"
#include "headbooth/config/cameras.h"
#include "headbooth/config/display.h"
#include "headbooth/config/gpio.h"
#include "headbooth/config/logging.h"
#include "headbooth/config/pipeline.h"
#include "headbooth/config/rig.h"
#include "headbooth/config/storage.h"

namespace headbooth::config {

/// The whole configuration; default-constructed it holds every documented default.
struct Config {
    CamerasConfig cameras;
    GpioConfig gpio;
    RigConfig rig;
    PipelineConfig pipeline;
    DisplayConfig display;
    StorageConfig storage;
    BatchConfig batch;
    BoothConfig booth;
    LoggingConfig logging;
};

/// Default configuration directory: headbooth.toml and conf.d/*.toml inside it.
inline constexpr const char* kDefaultConfigDir = "/etc/headbooth";

/// One problem found while loading. `line` is 0 when the problem has no line (unreadable file,
/// a cross-key check on defaults); `key` is the dotted key ("rig.flash_pulse") or empty.
struct ConfigIssue {
    std::string file;
    int line = 0;
    std::string key;
    std::string message;
    /// "headbooth.toml:12: rig.flash_pulse: "abc" is not a duration (use e.g. "300ms")"
    std::string format() const;
};

/// All problems of one load, in file order. what() lists them one per line.
class ConfigError : public std::runtime_error {
  public:
    explicit ConfigError(std::vector<ConfigIssue> issues);
    const std::vector<ConfigIssue>& issues() const { return issues_; }

  private:
    std::vector<ConfigIssue> issues_;
};

/// A successful load: the config, the files merged (in order) and notes about keys a later
/// file overrode ("conf.d/20-b.toml:3: rig.retries = 4 overrides conf.d/10-a.toml:2 (= 3)").
struct Loaded {
    Config config;
    std::vector<std::filesystem::path> files;
    std::vector<std::string> overrides;
};

/// The files `load(location)` reads, in merge order (later wins):
///  - empty location: kDefaultConfigDir as below;
///  - a directory D: D/headbooth.toml (if it exists) then D/conf.d/*.toml (if the directory
///    exists) sorted by file name, skipping names starting with '.';
///  - anything else: exactly that file (which must exist; no conf.d).
/// Throws ConfigError if a directory cannot be listed.
std::vector<std::filesystem::path> configFiles(const std::filesystem::path& location = {});

/// Loads and validates the files of `location` over the defaults. Throws ConfigError.
Loaded load(const std::filesystem::path& location = {});
/// Loads exactly these files, in this order, over the defaults. Throws ConfigError.
Loaded loadFiles(const std::vector<std::filesystem::path>& files);
/// Loads TOML text (tests, fuzzing); `name` stands in for the file name in messages.
Loaded loadString(std::string_view toml, std::string_view name = "<string>");

/// <state_dir>/background: where pipeline.detect.background_dir points when it is not set
/// (load() fills it in, dump() leaves it out again).
std::string derivedBackgroundDir(const StorageConfig& storage);
/// <state_dir>/rig/rig.json: where pipeline.fit.rig_file points when it is not set (load() fills
/// it in, dump() leaves it out again).
std::string derivedRigFile(const StorageConfig& storage);

/// The effective config as TOML that loads back to the same config (`headbooth config dump`).
std::string dump(const Config& config);
/// The commented example file: every key with its doc and default (config/examples/).
std::string exampleFile();
/// The Markdown key reference (the generated part of docs/config.md).
std::string referenceMarkdown();

}  // namespace headbooth::config
