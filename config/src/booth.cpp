// Field table of [booth] (headbooth/config/booth.h).
#include "schema.h"

namespace headbooth::config::detail {

void describe(Schema<BoothConfig>& s) {
    s.field("press_while_processing", &BoothConfig::pressWhileProcessing,
            "A button press while a head is being built: queue another capture, or refuse.")
        .names(kBusyPresses);
    s.field("queue_length", &BoothConfig::queueLength,
            "Captures that may wait for processing (press_while_processing = \"queue\").")
        .range(1, 100);
    s.field("control_socket", &BoothConfig::controlSocket, "Unix socket of the control interface.")
        .check([](const std::string& v) {
            return v.empty() || v.front() != '/' ? "must be an absolute path" : "";
        });
    s.field("control_group", &BoothConfig::controlGroup,
            "Group allowed to use the control socket.");
}

}  // namespace headbooth::config::detail
