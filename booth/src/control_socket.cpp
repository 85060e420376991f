#include "headbooth/booth/control_socket.h"

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <pwd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

namespace headbooth::booth {

namespace {

Result<sockaddr_un> socketAddress(const std::string& path) {
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    if (path.size() >= sizeof addr.sun_path)
        return makeError("BadPath", "control socket path too long: " + path);
    std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
    return addr;
}

nlohmann::json errorResponse(const std::string& code, const std::string& message) {
    return {{"ok", false}, {"error", {{"code", code}, {"message", message}}}};
}

/// Makes `path` free for bind(): nothing there, or a stale socket (removed). Never removes
/// anything else, and never a socket a live process answers on.
Result<void> clearStaleSocket(const std::string& path, const sockaddr_un& addr) {
    struct stat st {};
    if (::lstat(path.c_str(), &st) != 0) {
        if (errno == ENOENT) return {};
        return makeError("SocketFailed", path + ": " + std::strerror(errno));
    }
    if (!S_ISSOCK(st.st_mode))
        return makeError("SocketFailed", path +
                                             " exists and is not a socket; not removed (check "
                                             "booth.control_socket)");
    UniqueFd probe(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (probe.valid() &&
        ::connect(probe.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0)
        return makeError("Busy", path + " is in use: another headboothd answers on it");
    if (errno != ECONNREFUSED && errno != ENOENT)
        return makeError("SocketFailed",
                         path + ": cannot tell whether it is in use: " + std::strerror(errno));
    ::unlink(path.c_str());  // stale: its daemon is gone
    return {};
}

}  // namespace

Result<std::unique_ptr<ControlServer>> ControlServer::listen(EventLoop& loop,
                                                             const std::string& path,
                                                             const std::string& group,
                                                             Handler handler) {
    auto addr = socketAddress(path);
    if (!addr) return addr.error();
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
    if (!fd.valid())
        return makeError("SocketFailed", std::string("socket: ") + std::strerror(errno));
    if (auto free = clearStaleSocket(path, *addr); !free) return free.error();
    // Create the socket file with no access for others from the start (no chmod race).
    const mode_t old = ::umask(0117);
    const int rc =
        ::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr.value()), sizeof(sockaddr_un));
    ::umask(old);
    if (rc != 0) return makeError("SocketFailed", path + ": cannot bind: " + std::strerror(errno));
    std::optional<gid_t> gid;
    if (!group.empty()) {
        if (const struct group* g = ::getgrnam(group.c_str())) {
            gid = g->gr_gid;
            if (::chown(path.c_str(), static_cast<uid_t>(-1), g->gr_gid) != 0) {
                // Not fatal: without the group only root and the daemon's user can connect.
            }
        }
    }
    if (::listen(fd.get(), 8) != 0)
        return makeError("SocketFailed", path + ": cannot listen: " + std::strerror(errno));
    return std::unique_ptr<ControlServer>(
        new ControlServer(loop, std::move(fd), path, gid, std::move(handler)));
}

ControlServer::ControlServer(EventLoop& loop, UniqueFd fd, std::string path,
                             std::optional<gid_t> gid, Handler handler)
    : loop_(loop),
      listenFd_(std::move(fd)),
      path_(std::move(path)),
      gid_(gid),
      handler_(std::move(handler)) {
    loop_.watchFd(listenFd_.get(), POLLIN, [this](short) { accept(); });
    idleTimer_ = loop_.addTimer(
        std::chrono::seconds(1), [this] { dropIdle(); }, /*repeat=*/true);
}

void ControlServer::dropIdle() {
    const auto now = EventLoop::Clock::now();
    std::vector<int> late;
    for (const auto& [fd, c] : clients_)
        if (now > c.deadline) late.push_back(fd);
    for (int fd : late) {
        respond(fd, errorResponse("Timeout", "no complete request within " +
                                                 std::to_string(kRequestTimeout.count()) + " s"));
        drop(fd);
    }
}

ControlServer::~ControlServer() {
    loop_.cancelTimer(idleTimer_);
    for (auto& [fd, client] : clients_) loop_.unwatchFd(fd);
    loop_.unwatchFd(listenFd_.get());
    ::unlink(path_.c_str());
}

bool ControlServer::authorised(int fd) const {
    ucred cred{};
    socklen_t len = sizeof cred;
    if (::getsockopt(fd, SOL_SOCKET, SO_PEERCRED, &cred, &len) != 0) return false;
    if (cred.uid == 0 || cred.uid == ::getuid()) return true;
    if (!gid_) return false;
    if (cred.gid == *gid_) return true;
    // Supplementary groups of the peer: look the user up in the group database.
    if (const struct group* g = ::getgrgid(*gid_)) {
        (void)g;
        int ngroups = 64;
        std::vector<gid_t> groups(static_cast<std::size_t>(ngroups));
        // getgrouplist needs the user name; derive it from the uid.
        char buf[1024];
        passwd pw{};
        passwd* result = nullptr;
        if (::getpwuid_r(cred.uid, &pw, buf, sizeof buf, &result) == 0 && result) {
            if (::getgrouplist(result->pw_name, cred.gid, groups.data(), &ngroups) >= 0) {
                groups.resize(static_cast<std::size_t>(ngroups));
                return std::find(groups.begin(), groups.end(), *gid_) != groups.end();
            }
        }
    }
    return false;
}

void ControlServer::accept() {
    for (;;) {
        UniqueFd client(::accept4(listenFd_.get(), nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
        if (!client.valid()) return;  // EAGAIN or a transient error: wait for the next POLLIN
        if (!authorised(client.get())) {
            respond(client.get(), errorResponse("Forbidden", "not allowed to control the booth"));
            continue;
        }
        if (clients_.size() >= kMaxClients) {
            // Every slot taken: the connection that has waited longest for its request to
            // complete gives its slot up, so clients that hold slots without finishing a
            // request (slow, dripping, idle) cannot lock out one that asks right away.
            const auto oldest = std::min_element(
                clients_.begin(), clients_.end(),
                [](const auto& a, const auto& b) { return a.second.since < b.second.since; });
            respond(oldest->first,
                    errorResponse("Busy", "too many control connections; this one was the "
                                          "oldest without a complete request"));
            drop(oldest->first);
        }
        const int fd = client.get();
        const auto now = EventLoop::Clock::now();
        clients_[fd] = Client{std::move(client), {}, false, now + kRequestTimeout, now};
        loop_.watchFd(fd, POLLIN, [this, fd](short) { readable(fd); });
    }
}

void ControlServer::respond(int fd, const nlohmann::json& response) {
    // Replace invalid UTF-8 (a client's bytes echoed in an error) instead of throwing.
    const std::string line =
        response.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    // Responses are small; a client that does not read gets its reply truncated, not a stall.
    [[maybe_unused]] auto n = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

void ControlServer::drop(int fd) {
    loop_.unwatchFd(fd);
    clients_.erase(fd);
}

void ControlServer::readable(int fd) {
    auto it = clients_.find(fd);
    if (it == clients_.end()) return;
    Client& c = it->second;
    char buf[1024];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR)) {
        drop(fd);
        return;
    }
    if (n < 0) return;
    for (ssize_t i = 0; i < n; ++i) {
        const char ch = buf[i];
        if (ch != '\n') {
            if (c.discarding) continue;
            c.buffer.push_back(ch);
            if (c.buffer.size() > kMaxRequest) {
                respond(fd, errorResponse("TooLong", "request longer than " +
                                                         std::to_string(kMaxRequest) + " bytes"));
                c.buffer.clear();
                c.discarding = true;
            }
            continue;
        }
        if (c.discarding) {
            c.discarding = false;
            continue;
        }
        std::string line;
        line.swap(c.buffer);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        nlohmann::json request;
        std::string cmd;
        if (!line.empty() && line.front() == '{') {
            request = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
            if (request.is_discarded() || !request.is_object() || !request.contains("cmd") ||
                !request["cmd"].is_string()) {
                respond(fd, errorResponse("BadRequest", "expected {\"cmd\": \"...\"}"));
                continue;
            }
            cmd = request["cmd"].get<std::string>();
        } else {
            cmd = line;
            request = {{"cmd", cmd}};
        }
        nlohmann::json response;
        try {
            response = handler_(cmd, request);
        } catch (const std::exception& e) {
            response = errorResponse("Internal", e.what());
        }
        respond(fd, response);
        c.deadline = EventLoop::Clock::now() + kRequestTimeout;  // for the next request
        c.since = EventLoop::Clock::now();
    }
}

Result<nlohmann::json> controlRequest(const std::string& path, const std::string& request,
                                      std::chrono::milliseconds timeout) {
    auto addr = socketAddress(path);
    if (!addr) return addr.error();
    UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
    if (!fd.valid()) return makeError("NoDaemon", std::string("socket: ") + std::strerror(errno));
    if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr.value()),
                  sizeof(sockaddr_un)) != 0)
        return makeError("NoDaemon", "cannot reach the booth daemon at " + path + ": " +
                                         std::strerror(errno) + " (is headboothd running?)");
    const std::string line = request + "\n";
    std::string response;
    if (::send(fd.get(), line.data(), line.size(), MSG_NOSIGNAL) !=
        static_cast<ssize_t>(line.size())) {
        // The daemon may have answered and closed before reading (not authorised, no free
        // slot): its answer says why, better than "cannot send".
        const int err = errno;
        char buf[4096];
        pollfd p{fd.get(), POLLIN, 0};
        const ssize_t n = ::poll(&p, 1, 200) > 0 ? ::recv(fd.get(), buf, sizeof buf, 0) : -1;
        if (n > 0) response.assign(buf, static_cast<std::size_t>(n));
        const auto refusal = nlohmann::json::parse(response.substr(0, response.find('\n')),
                                                   nullptr, false);
        if (refusal.is_object() && refusal.contains("error") && refusal["error"].is_object())
            return makeError(refusal["error"].value("code", "Refused"),
                             "the booth daemon at " + path + " refused: " +
                                 refusal["error"].value("message", ""));
        return makeError("NoDaemon", "cannot send to " + path + ": " + std::strerror(err));
    }
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (response.find('\n') == std::string::npos) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
            deadline - std::chrono::steady_clock::now());
        if (left.count() <= 0) return makeError("Timeout", "no answer from the booth daemon");
        pollfd p{fd.get(), POLLIN, 0};
        if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) continue;
        char buf[4096];
        const ssize_t n = ::recv(fd.get(), buf, sizeof buf, 0);
        if (n <= 0) return makeError("BadResponse", "the booth daemon closed the connection");
        response.append(buf, static_cast<std::size_t>(n));
        if (response.size() > 1 << 20) return makeError("BadResponse", "response too long");
    }
    response.resize(response.find('\n'));
    auto json = nlohmann::json::parse(response, nullptr, false);
    if (json.is_discarded()) return makeError("BadResponse", "the booth daemon sent invalid JSON");
    return json;
}

}  // namespace headbooth::booth
