#pragma once
// Subcommand registry of the `headbooth` CLI. Each cmd_<group>.cpp defines one static
// RegisterCommand that adds its CLI11 subcommand; main.cpp only parses and dispatches.
//
// Exit codes (docs/cli.md): 0 ok, 1 processing failed, 2 usage or input error.

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

namespace headbooth::cli {

enum ExitCode : int { kExitOk = 0, kExitFailed = 1, kExitUsage = 2 };

/// Options every subcommand shares, filled by main before the subcommand's callback runs.
struct Context {
    std::string configPath;  ///< --config FILE; empty: /etc/headbooth/headbooth.toml + conf.d
    int exitCode = kExitOk;  ///< set by the subcommand callback
};

struct Command {
    std::string name;
    int order;  ///< position in --help
    std::function<void(CLI::App& parent, Context& ctx)> setup;
};

std::vector<Command>& registry();

/// "1600x1200" / "9 X 6" → {1600, 1200}: two unsigned numbers of up to 5 digits joined by x or X,
/// optional blanks around them; nothing for anything else ("1600x1200px", "-3x4", "1600").
std::optional<std::pair<int, int>> parseAxB(const std::string& text);

struct RegisterCommand {
    RegisterCommand(std::string name, int order, std::function<void(CLI::App&, Context&)> setup) {
        registry().push_back({std::move(name), order, std::move(setup)});
    }
};

/// Help-order slots, so that `headbooth --help` lists groups in a stable, sensible order.
namespace order {
inline constexpr int kProcess = 10, kBatch = 20, kDetect = 30, kFit = 31, kTexture = 32,
                     kGallery = 35, kRender = 40, kFixtures = 50, kTemplate = 51, kEval = 60,
                     kConfig = 70, kCalibrate = 80, kCameras = 81, kCapture = 82, kStatus = 90,
                     kTrigger = 91;
}

}  // namespace headbooth::cli
