#pragma once
// The booth's control socket (DESIGN.md §8): a Unix stream socket, one request per line, one
// JSON response line per request. Requests are plain words ("status", "trigger", "reload") or a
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
    /// A connection that sends nothing for this long is closed, so that silent clients cannot
    /// hold every slot.
    static constexpr std::chrono::seconds kIdleTimeout{10};
    /// Returns the JSON response for a command; throw nothing.
    using Handler =
        std::function<nlohmann::json(const std::string& cmd, const nlohmann::json& request)>;

    /// Binds `path` (replacing a stale socket file), mode 0660, group `group` when it exists.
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
        bool discarding = false;  ///< inside an over-long line
        EventLoop::Clock::time_point lastActivity = EventLoop::Clock::now();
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
/// response line. Errors: "NoDaemon" (socket missing / refused), "Timeout", "BadResponse".
Result<nlohmann::json> controlRequest(const std::string& path, const std::string& request,
                                      std::chrono::milliseconds timeout = std::chrono::seconds(5));

}  // namespace headbooth::booth
