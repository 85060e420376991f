#pragma once
// The booth's control socket (docs/architecture.md §8): a Unix stream socket, one request per line,
// one JSON response line per request. Requests are plain words ("status", "trigger", "reload") or a
// JSON object {"cmd": "status"}. Lines over kMaxRequest bytes, malformed requests and
// unauthorised peers get an error response; nothing a client sends can stop the daemon.
// Peers are checked with SO_PEERCRED: root, the daemon's own uid, or a member of the
// configured group.

#include <sys/types.h>

#include <chrono>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "headbooth/booth/event_loop.h"
#include "headbooth/result.h"

namespace headbooth::booth {

class ControlServer {
  public:
    static constexpr std::size_t kMaxRequest = 4096;
    static constexpr std::size_t kMaxClients = 16;
    /// Each request line must be complete within this time of the connection or of the
    /// previous answer, however the bytes trickle in (a deadline, not an idle timer that each
    /// byte would reset); a connection that misses it is closed.
    static constexpr std::chrono::seconds kRequestTimeout{5};
    /// Returns the JSON response for a command; throw nothing.
    using Handler =
        std::function<nlohmann::json(const std::string& cmd, const nlohmann::json& request)>;

    /// Binds `path`, mode 0660, group `group` when it exists. An existing `path` is removed only
    /// when it is a socket nobody listens on (a stale one): a regular file or any other kind is
    /// an error ("SocketFailed") and left alone, and a socket another process serves is "Busy".
    static Result<std::unique_ptr<ControlServer>> listen(EventLoop& loop, const std::string& path,
                                                         const std::string& group, Handler handler);
    ~ControlServer();

    const std::string& path() const { return path_; }

  private:
    ControlServer(EventLoop& loop, UniqueFd fd, std::string path, std::optional<gid_t> gid,
                  Handler handler);
    void accept();
    void readable(int fd);
    void respond(int fd, const nlohmann::json& response);
    void drop(int fd);
    bool authorised(int fd) const;

    void dropIdle();

    struct Client {
        UniqueFd fd;
        std::string buffer;
        bool discarding = false;                ///< inside an over-long line
        EventLoop::Clock::time_point deadline;  ///< for the request line being read
        EventLoop::Clock::time_point since;     ///< connected
    };
    EventLoop::TimerId idleTimer_ = 0;
    EventLoop& loop_;
    UniqueFd listenFd_;
    std::string path_;
    std::optional<gid_t> gid_;
    Handler handler_;
    std::map<int, Client> clients_;
};

/// Client side (headbooth status / trigger): sends one request, waits up to `timeout` for the
/// response line. Errors: "NoDaemon" (socket missing / refused), "Timeout", "BadResponse", and
/// the daemon's refusal when it answers without reading the request ("Forbidden", "Busy").
Result<nlohmann::json> controlRequest(const std::string& path, const std::string& request,
                                      std::chrono::milliseconds timeout = std::chrono::seconds(5));

}  // namespace headbooth::booth
