#pragma once
// [booth]: the daemon's behaviour (docs/architecture.md §8).

#include <string>

#include "headbooth/config/enum_names.h"

namespace headbooth::config {

enum class BusyPress { Queue, Refuse };
inline constexpr EnumTable<BusyPress, 2> kBusyPresses{
    {{BusyPress::Queue, "queue"}, {BusyPress::Refuse, "refuse"}}};
constexpr std::string_view toString(BusyPress v) {
    return nameOf(kBusyPresses, v);
}

struct BoothConfig {
    BusyPress pressWhileProcessing = BusyPress::Refuse;
    int queueLength = 3;  ///< captures waiting for processing when pressing queues
    std::string controlSocket = "/run/headbooth/control.sock";
    std::string controlGroup = "headbooth";  ///< group allowed to use the control socket
};

}  // namespace headbooth::config
