// headboothd — the booth appliance. Thin: parse the command line, hand over to runDaemon().
#include <CLI/CLI.hpp>

#include "headbooth/booth/daemon.h"
#include "headbooth/booth/pipeline_processor.h"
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
    return headbooth::booth::runDaemon(options);
}
