// headbooth — the operator CLI. Thin: build the command tree, parse, run one subcommand.
#include <algorithm>
#include <exception>
#include <iostream>
#include <regex>

#include "command.h"
#include "headbooth/config/version.h"

namespace headbooth::cli {
std::vector<Command>& registry() {
    static std::vector<Command> commands;
    return commands;
}

std::optional<std::pair<int, int>> parseAxB(const std::string& text) {
    static const std::regex re(R"(^\s*(\d{1,5})\s*[xX]\s*(\d{1,5})\s*$)");
    std::smatch m;
    if (!std::regex_match(text, m, re)) return std::nullopt;
    return std::pair{std::stoi(m[1]), std::stoi(m[2])};
}
}  // namespace headbooth::cli

int main(int argc, char** argv) {
    using namespace headbooth::cli;
    CLI::App app{"headbooth — two photographs in, a textured 3D head out.\n"
                 "Exit status: 0 ok, 1 processing failed, 2 usage or input error."};
    app.set_version_flag("--version",
                         std::string("headbooth ") + headbooth::versionString() + " (git " +
                             headbooth::gitRevision() + ")");
    Context ctx;
    app.add_option("--config", ctx.configPath,
                   "Config file (default /etc/headbooth/headbooth.toml plus conf.d/*.toml)");
    app.require_subcommand(1);

    auto& commands = registry();
    std::sort(commands.begin(), commands.end(),
              [](const Command& a, const Command& b) { return a.order < b.order; });
    for (const Command& c : commands) c.setup(app, ctx);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        app.exit(e);
        return kExitUsage;
    } catch (const std::exception& e) {
        std::cerr << "headbooth: " << e.what() << "\n";
        return kExitFailed;
    }
    return ctx.exitCode;
}
