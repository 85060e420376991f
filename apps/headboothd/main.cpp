// headboothd — the booth appliance. Thin: parse the command line, hand over to runDaemon().
#include <filesystem>
#include <iostream>
#include <optional>

#include <CLI/CLI.hpp>

#include "headbooth/booth/daemon.h"
#include "headbooth/booth/pid_lock.h"
#include "headbooth/booth/pipeline_processor.h"
#include "headbooth/config/config.h"
#include "headbooth/config/version.h"

int main(int argc, char** argv) {
    CLI::App app{
        "headboothd — the headbooth booth daemon (run by systemd: headbooth.service).\n"
        "Exit status: 0 stopped, 1 start-up failure, 2 configuration error."};
    app.set_version_flag("--version", std::string("headboothd ") + headbooth::versionString() +
                                          " (git " + headbooth::gitRevision() + ")");
    headbooth::booth::DaemonOptions options;
    std::string config, dump;
    app.add_option("--config", config,
                   "Config file or directory (default /etc/headbooth: headbooth.toml + conf.d)");
    app.add_option("--dump-frames", dump,
                   "Debugging: write the first frame drawn after every screen change to DIR");
    CLI11_PARSE(app, argc, argv);
    options.configPath = config;
    options.dumpFramesDir = dump;
    // The real pipeline (models loaded once, on the processing worker).
    options.processor = [](const headbooth::config::Config& c) {
        return headbooth::booth::pipelineProcessorFactory(c.pipeline)();
    };
    options.pipelineVersion = headbooth::pipeline::pipelineVersion();
    // One daemon per state directory, decided before anything opens a camera or the socket. A
    // config that does not load is left to runDaemon, which reports it (exit 2).
    std::optional<headbooth::booth::PidLock> instance;
    try {
        const std::filesystem::path state = headbooth::config::load(config).config.storage.stateDir;
        std::error_code ec;
        std::filesystem::create_directories(state, ec);
        auto lock = headbooth::booth::PidLock::acquire(state / "headboothd.lock");
        if (!lock) {
            std::cerr << "headboothd: " << lock.error().code << ": " << lock.error().message
                      << (lock.error().code == "Busy"
                              ? ": another headboothd runs with the state directory " +
                                    state.string() + "; not starting a second one"
                              : std::string())
                      << "\n";
            return 1;
        }
        instance = std::move(*lock);
    } catch (const headbooth::config::ConfigError&) {
    }
    return headbooth::booth::runDaemon(options);
}
