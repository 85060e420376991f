#pragma once
// systemd service notification (sd_notify): READY=1 after initialisation, STATUS= with the
// booth state, WATCHDOG=1 pings from the main loop at half of WATCHDOG_USEC (MPD's habit).
// Outside systemd (no NOTIFY_SOCKET) every call is a cheap no-op.

#include <chrono>
#include <optional>
#include <string>

#include "headbooth/booth/event_loop.h"

namespace headbooth::booth {

class ServiceNotifier {
  public:
    ServiceNotifier();
    bool enabled() const { return enabled_; }
    void ready();
    void status(const std::string& text);
    void stopping();
    void reloading();
    void watchdogPing();
    /// Watchdog interval requested by systemd (WATCHDOG_USEC for this pid), if any.
    std::optional<std::chrono::microseconds> watchdogInterval() const { return watchdog_; }
    /// Pings the watchdog from `loop` at half the interval; does nothing without a watchdog.
    void startWatchdog(EventLoop& loop);

  private:
    void send(const std::string& message);
    bool enabled_ = false;
    std::optional<std::chrono::microseconds> watchdog_;
    std::string lastStatus_;
};

}  // namespace headbooth::booth
