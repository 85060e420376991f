// `headbooth status [--json]`: asks the running booth daemon (control socket) how it is.
#include <iostream>

#include "command.h"
#include "headbooth/booth/control_socket.h"
#include "headbooth/config/config.h"

namespace headbooth::cli {

/// The control socket path: --socket, else booth.control_socket of the config. Shared with
/// cmd_trigger.cpp.
std::optional<std::string> controlSocketPath(const Context& ctx, const std::string& given) {
    if (!given.empty()) return given;
    try {
        return config::load(ctx.configPath).config.booth.controlSocket;
    } catch (const config::ConfigError& e) {
        for (const auto& issue : e.issues()) std::cerr << issue.format() << "\n";
        return std::nullopt;
    }
}

/// "CODE: message" of a daemon's error answer ({"ok": false, "error": {...}}), or its JSON
/// text when it has no error object. Shared with cmd_trigger.cpp.
std::string describeRefusal(const nlohmann::json& r) {
    if (r.contains("error") && r["error"].is_object())
        return r["error"].value("code", "Refused") + ": " + r["error"].value("message", "");
    return r.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

namespace {

void printHuman(const nlohmann::json& s) {
    std::cout << "state:        " << s.value("state", "?") << "\n";
    std::cout << "status:       " << s.value("status", "") << "\n";
    if (s.contains("cameras"))
        for (const auto& [role, c] : s["cameras"].items())
            std::cout << "camera " << role << ": " << c.value("backend", "") << ", "
                      << c.value("state", "") << "\n";
    if (!s.value("camera_problem", "").empty())
        std::cout << "camera problem: " << s.value("camera_problem", "") << "\n";
    std::cout << "last session: " << s.value("last_session", "") << "\n";
    if (!s.value("last_error", "").empty())
        std::cout << "last error:   " << s.value("last_error", "") << "\n";
    if (s.contains("disk") && s["disk"].contains("free_bytes"))
        std::cout << "disk free:    " << (s["disk"]["free_bytes"].get<std::uint64_t>() >> 20)
                  << " MiB" << (s["disk"].value("full", false) ? " (below min_free: full)" : "")
                  << "\n";
    if (s.contains("captures"))
        std::cout << "captures:     " << s["captures"].value("ok", 0) << " ok, "
                  << s["captures"].value("failed", 0) << " failed\n";
    if (s.contains("processing"))
        std::cout << "processing:   " << s["processing"].value("ok", 0) << " ok, "
                  << s["processing"].value("failed", 0) << " failed\n";
    if (s.contains("last_reload_error"))
        std::cout << "last reload refused: " << s.value("last_reload_error", "") << "\n";
}

void setup(CLI::App& parent, Context& ctx) {
    auto json = std::make_shared<bool>(false);
    auto socket = std::make_shared<std::string>();
    CLI::App* cmd = parent.add_subcommand(
        "status",
        "Show the booth daemon's state (cameras, last session, disk). Exit 1 if the "
        "daemon does not answer");
    cmd->add_flag("--json", *json, "Print the daemon's JSON answer");
    cmd->add_option("--socket", *socket, "Control socket (default: booth.control_socket)");
    cmd->fallthrough();
    cmd->callback([&ctx, json, socket] {
        auto path = controlSocketPath(ctx, *socket);
        if (!path) {
            ctx.exitCode = kExitUsage;
            return;
        }
        auto r = booth::controlRequest(*path, "status");
        if (!r) {
            std::cerr << "headbooth status: " << r.error().code << ": " << r.error().message
                      << "\n";
            ctx.exitCode = kExitFailed;
            return;
        }
        if (*json)
            std::cout << r->dump(2) << "\n";
        else if (!r->value("ok", false))
            std::cerr << "headbooth status: " << describeRefusal(*r) << "\n";
        else
            printHuman(*r);
        ctx.exitCode = r->value("ok", false) ? kExitOk : kExitFailed;
    });
}

const RegisterCommand reg("status", order::kStatus, setup);

}  // namespace
}  // namespace headbooth::cli
