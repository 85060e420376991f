#include "headbooth/booth/notify.h"

#include <systemd/sd-daemon.h>

#include <cstdlib>

namespace headbooth::booth {

ServiceNotifier::ServiceNotifier() {
    enabled_ = std::getenv("NOTIFY_SOCKET") != nullptr;
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
}

void ServiceNotifier::send(const std::string& message) {
    if (enabled_) sd_notify(0, message.c_str());
}

void ServiceNotifier::ready() {
    send("READY=1");
}
void ServiceNotifier::stopping() {
    send("STOPPING=1");
}
void ServiceNotifier::reloading() {
    send("RELOADING=1");
}
void ServiceNotifier::watchdogPing() {
    send("WATCHDOG=1");
}

void ServiceNotifier::status(const std::string& text) {
    if (text == lastStatus_) return;
    lastStatus_ = text;
    send("STATUS=" + text);
}

void ServiceNotifier::startWatchdog(EventLoop& loop) {
    if (!watchdog_) return;
    watchdogPing();
    loop.addTimer(
        *watchdog_ / 2, [this] { watchdogPing(); }, /*repeat=*/true);
}

}  // namespace headbooth::booth
