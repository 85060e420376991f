// `headbooth trigger`: as if the visitor pressed the button (control socket "trigger").
#include <iostream>

#include "command.h"
#include "headbooth/booth/control_socket.h"

namespace headbooth::cli {

std::optional<std::string> controlSocketPath(const Context& ctx, const std::string& given);
std::string describeRefusal(const nlohmann::json& response);

namespace {

void setup(CLI::App& parent, Context& ctx) {
    auto socket = std::make_shared<std::string>();
    CLI::App* cmd = parent.add_subcommand(
        "trigger",
        "Start a capture on the running booth as if the button was pressed. Exit 1 "
        "if the daemon does not answer or refuses (busy, unavailable)");
    cmd->add_option("--socket", *socket, "Control socket (default: booth.control_socket)");
    cmd->fallthrough();
    cmd->callback([&ctx, socket] {
        auto path = controlSocketPath(ctx, *socket);
        if (!path) {
            ctx.exitCode = kExitUsage;
            return;
        }
        auto r = booth::controlRequest(*path, "trigger");
        if (!r) {
            std::cerr << "headbooth trigger: " << r.error().code << ": " << r.error().message
                      << "\n";
            ctx.exitCode = kExitFailed;
            return;
        }
        if (!r->value("ok", false)) {
            std::cerr << "headbooth trigger: " << describeRefusal(*r) << "\n";
            ctx.exitCode = kExitFailed;
            return;
        }
        const bool accepted = r->value("accepted", false);
        std::cout << (accepted ? "triggered" : "not accepted") << " (state "
                  << r->value("state", "?") << (r->value("queued", false) ? ", queued" : "")
                  << ")\n";
        ctx.exitCode = accepted ? kExitOk : kExitFailed;
    });
}

const RegisterCommand reg("trigger", order::kTrigger, setup);

}  // namespace
}  // namespace headbooth::cli
