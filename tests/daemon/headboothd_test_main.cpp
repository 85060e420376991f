// headboothd built with the cheap test processor (test_processor.h) instead of the pipeline:
// the same daemon code (runDaemon), so the e2e tests exercise the real binary's event loop,
// capture, storage, control socket and systemd notification paths.
#include <cstring>
#include <string>

#include "headbooth/booth/daemon.h"
#include "test_processor.h"

int main(int argc, char** argv) {
    headbooth::booth::DaemonOptions options;
    for (int i = 1; i + 1 < argc; i += 2) {
        if (std::strcmp(argv[i], "--config") == 0) options.configPath = argv[i + 1];
        if (std::strcmp(argv[i], "--dump-frames") == 0) options.dumpFramesDir = argv[i + 1];
    }
    options.pipelineVersion = headbooth::booth::test::kTestPipelineVersion;
    options.processor = [](const headbooth::config::Config&) {
        return std::make_unique<headbooth::booth::test::TestSessionProcessor>();
    };
    return headbooth::booth::runDaemon(options);
}
