// `headbooth cameras list`: the V4L2 devices and libcamera cameras this machine has, with formats.
#include <iostream>
#include <nlohmann/json.hpp>

#include "command.h"
#include "headbooth/capture/libcamera_camera.h"
#include "headbooth/capture/v4l2_camera.h"

namespace headbooth::cli {
namespace {

std::string sizesText(const std::vector<std::pair<int, int>>& sizes, std::size_t max = 12) {
    std::string s;
    for (std::size_t i = 0; i < sizes.size() && i < max; ++i)
        s +=
            (i ? " " : "") + std::to_string(sizes[i].first) + "x" + std::to_string(sizes[i].second);
    if (sizes.size() > max) s += " … (" + std::to_string(sizes.size()) + " sizes)";
    return s;
}

int listCameras(bool json) {
    using namespace headbooth::capture;
    const auto v4l2 = listV4l2Devices(systemV4l2Device());
    const auto lc = listLibcameraCameras();
    if (json) {
        nlohmann::json j{{"v4l2", nlohmann::json::array()}, {"libcamera", nlohmann::json::array()}};
        for (const auto& d : v4l2) {
            nlohmann::json formats = nlohmann::json::array();
            for (const auto& f : d.formats)
                formats.push_back(
                    {{"fourcc", f.fourcc}, {"description", f.description}, {"sizes", f.sizes}});
            j["v4l2"].push_back({{"path", d.path},
                                 {"card", d.card},
                                 {"driver", d.driver},
                                 {"bus", d.bus},
                                 {"by_id", d.links},
                                 {"formats", formats}});
        }
        if (lc) {
            for (const auto& c : *lc) {
                nlohmann::json formats = nlohmann::json::array();
                for (const auto& [pf, sizes] : c.formats)
                    formats.push_back({{"format", pf}, {"sizes", sizes}});
                j["libcamera"].push_back({{"id", c.id},
                                          {"model", c.model},
                                          {"location", c.location},
                                          {"formats", formats}});
            }
        } else {
            j["libcamera_error"] = lc.error().message;
        }
        std::cout << j.dump(2) << "\n";
        return kExitOk;
    }
    std::cout << "V4L2 video capture devices:\n";
    if (v4l2.empty()) std::cout << "  none (no /dev/video* capture node on this machine)\n";
    for (const auto& d : v4l2) {
        std::cout << "  " << d.path << "  \"" << d.card << "\" (" << d.driver << ", " << d.bus
                  << ")\n";
        for (const auto& l : d.links) std::cout << "      by-id: " << l << "\n";
        for (const auto& f : d.formats)
            std::cout << "      " << f.fourcc << " (" << f.description
                      << "): " << sizesText(f.sizes) << "\n";
    }
    std::cout << "libcamera cameras:\n";
    if (!lc) {
        std::cout << "  unavailable: " << lc.error().message << "\n";
    } else if (lc->empty()) {
        std::cout << "  none (libcamera found no camera on this machine)\n";
    } else {
        for (const auto& c : *lc) {
            std::cout << "  " << c.id << "  \"" << c.model << "\""
                      << (c.location.empty() ? "" : " (" + c.location + ")") << "\n";
            for (const auto& [pf, sizes] : c.formats)
                std::cout << "      " << pf << ": " << sizesText(sizes) << "\n";
        }
    }
    if (v4l2.empty() && (!lc || lc->empty()))
        std::cout << "No cameras are present. Fixture cameras (headbooth capture --fixture DIR) "
                     "work without hardware.\n";
    return kExitOk;
}

const RegisterCommand kCameras("cameras", order::kCameras, [](CLI::App& app, Context& ctx) {
    auto* cmd = app.add_subcommand("cameras", "List the cameras this machine has");
    cmd->require_subcommand(1);
    auto* list =
        cmd->add_subcommand("list", "V4L2 devices and libcamera cameras with their formats");
    static bool json = false;
    list->add_flag("--json", json, "Machine-readable output");
    list->callback([&ctx] { ctx.exitCode = listCameras(json); });
});

}  // namespace
}  // namespace headbooth::cli
