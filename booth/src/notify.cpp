#include "headbooth/booth/notify.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <cstring>

namespace headbooth::booth {

ServiceNotifier::ServiceNotifier() {
    enabled_ = std::getenv("NOTIFY_SOCKET") != nullptr;
    std::uint64_t usec = 0;
    if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) watchdog_ = std::chrono::microseconds(usec);
}

void ServiceNotifier::send(const std::string& message) {
    // Not sd_notify(): it sends on a blocking socket, and a notify socket whose reader lags
    // (queue full) would then stall the event loop — watchdog pings included. A message that
    // does not fit at once is dropped; the kernel adds our credentials (systemd uses
    // SO_PASSCRED), which is all NotifyAccess=main needs.
    if (!enabled_) return;
    const char* path = std::getenv("NOTIFY_SOCKET");
    if (!path || !*path) return;
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    const std::size_t len = std::strlen(path);
    if (len >= sizeof addr.sun_path || (path[0] != '/' && path[0] != '@')) return;
    std::memcpy(addr.sun_path, path, len);
    if (path[0] == '@') addr.sun_path[0] = '\0';  // abstract namespace
    const socklen_t alen =
        static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + len + (path[0] == '@' ? 0 : 1));
    const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    if (fd < 0) return;
    // A full queue (EAGAIN: the reader lags, max_dgram_qlen is 10) drops a watchdog ping — the
    // next one follows — but READY=1, RELOADING=1, STOPPING=1 and STATUS= are state changes the
    // manager must see: those are retried a few times, stalling the loop for at most ~20 ms.
    const bool droppable = message.rfind("WATCHDOG=", 0) == 0;
    for (int attempt = 0;; ++attempt) {
        const auto n = ::sendto(fd, message.data(), message.size(), MSG_NOSIGNAL | MSG_DONTWAIT,
                                reinterpret_cast<const sockaddr*>(&addr), alen);
        if (n >= 0 || droppable || attempt >= 10 || (errno != EAGAIN && errno != EWOULDBLOCK))
            break;
        ::usleep(2000);
    }
    ::close(fd);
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
