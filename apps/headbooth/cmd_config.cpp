// `headbooth config check [FILE]`, `headbooth config dump`, `headbooth config example`.
#include <iostream>

#include "command.h"
#include "headbooth/config/config.h"

namespace headbooth::cli {
namespace {

namespace cfg = headbooth::config;

/// Loads FILE (or --config, or the default location); on errors prints them all to stderr and
/// returns nullopt.
std::optional<cfg::Loaded> loadOrReport(const std::string& location, const char* what) {
    try {
        return cfg::load(location);
    } catch (const cfg::ConfigError& e) {
        for (const cfg::ConfigIssue& issue : e.issues()) std::cerr << issue.format() << "\n";
        std::cerr << "headbooth config " << what << ": " << e.issues().size() << " error"
                  << (e.issues().size() == 1 ? "" : "s") << "\n";
        return std::nullopt;
    }
}

void setup(CLI::App& parent, Context& ctx) {
    CLI::App* group = parent.add_subcommand("config", "Check and show the configuration");
    group->require_subcommand(1);
    group->fallthrough();  // so that --config may follow the subcommand

    auto file = std::make_shared<std::string>();
    CLI::App* check = group->add_subcommand(
        "check",
        "Validate the configuration: FILE alone, or (default) the --config location or "
        "/etc/headbooth with conf.d/*.toml. Lists every error; exit 2 if there is any");
    check->add_option("FILE", *file,
                      "Config file, or a directory holding headbooth.toml + conf.d/");
    check->fallthrough();
    check->callback([&ctx, file] {
        const std::string location = file->empty() ? ctx.configPath : *file;
        auto loaded = loadOrReport(location, "check");
        if (!loaded) {
            ctx.exitCode = kExitUsage;
            return;
        }
        for (const std::string& note : loaded->overrides) std::cout << "note: " << note << "\n";
        if (loaded->files.empty())
            std::cout << "ok: no config files found, all defaults\n";
        else
            for (const auto& f : loaded->files) std::cout << "ok: " << f.string() << "\n";
        ctx.exitCode = kExitOk;
    });

    CLI::App* dump = group->add_subcommand(
        "dump", "Print the effective configuration (defaults + all files merged) as TOML");
    dump->fallthrough();
    dump->callback([&ctx] {
        auto loaded = loadOrReport(ctx.configPath, "dump");
        if (!loaded) {
            ctx.exitCode = kExitUsage;
            return;
        }
        std::cout << "# headbooth effective configuration, from: ";
        if (loaded->files.empty()) std::cout << "defaults only";
        for (std::size_t i = 0; i < loaded->files.size(); ++i)
            std::cout << (i ? ", " : "") << loaded->files[i].string();
        std::cout << "\n\n" << cfg::dump(loaded->config);
        ctx.exitCode = kExitOk;
    });

    CLI::App* example = group->add_subcommand(
        "example", "Print a commented config file with every key at its default");
    example->callback([&ctx] {
        std::cout << cfg::exampleFile();
        ctx.exitCode = kExitOk;
    });
}

const RegisterCommand kRegister("config", order::kConfig, setup);

}  // namespace
}  // namespace headbooth::cli
