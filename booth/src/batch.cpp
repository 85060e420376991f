#include "headbooth/booth/batch.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <deque>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "headbooth/utf8.h"

namespace headbooth::booth {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

std::string timestamp(const char* fmt) {
    const std::time_t t = std::time(nullptr);
    std::tm tm{};
    localtime_r(&t, &tm);
    char buf[64];
    std::strftime(buf, sizeof buf, fmt, &tm);
    return buf;
}

// Session ids are directory names and reasons quote files: any bytes. The JSON writer needs
// valid UTF-8 (else it throws), and so does the gallery.
std::string jsonText(const nlohmann::json& j) {
    return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string htmlEscape(const std::string& raw) {
    const std::string s = validUtf8(raw);
    std::string out;
    for (char c : s) {
        switch (c) {
            case '&':
                out += "&amp;";
                break;
            case '<':
                out += "&lt;";
                break;
            case '>':
                out += "&gt;";
                break;
            case '"':
                out += "&quot;";
                break;
            default:
                out += c;
        }
    }
    return out;
}

// Waits while the booth daemon holds its busy lock (it takes LOCK_EX while a visitor is being
// served); we take LOCK_SH for an instant. Polls so that a stop request is still noticed.
// A wait is said once when it begins and once when it ends (with its length), so that a run
// that stands still says why.
void yieldToBooth(const fs::path& lockPath, const std::atomic<bool>& stop,
                  const std::function<void(const std::string&)>& log) {
    if (lockPath.empty()) return;
    const int fd = ::open(lockPath.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return;  // no daemon on this machine
    const auto t0 = Clock::now();
    bool waited = false;
    while (!stop && ::flock(fd, LOCK_SH | LOCK_NB) != 0) {
        if (!waited)
            log("batch: waiting: the booth is serving a visitor (" + lockPath.string() +
                " is locked); the next session starts when it is released");
        waited = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    if (waited) {
        std::ostringstream line;
        line << "batch: " << (stop ? "stopped while waiting" : "the booth is idle again")
             << " after " << std::fixed << std::setprecision(1) << secondsSince(t0) << " s";
        log(line.str());
    }
    ::flock(fd, LOCK_UN);
    ::close(fd);
}

std::string formatNumber(const nlohmann::json& v) {
    if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.4g", v.get<double>());
    return buf;
}

// A metric as the gallery shows it: numbers to 4 significant digits, strings and booleans as
// they are, a flat object of those as "front 0.994, profile 0.986". Nested structures (per-step
// fit logs and the like) are left to the summary JSON: "" = not shown.
std::string metricText(const nlohmann::json& v) {
    if (v.is_number()) return formatNumber(v);
    if (v.is_string()) return v.get<std::string>();
    if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
    if (!v.is_object() || v.empty()) return "";
    std::string out;
    for (const auto& [k, x] : v.items()) {
        if (!x.is_number() && !x.is_string() && !x.is_boolean()) return "";
        out += (out.empty() ? "" : ", ") + k + " " + metricText(x);
    }
    return out;
}

fs::path findPreview(const fs::path& output) {
    for (const char* name : {"contact_sheet.png", "preview.png", "texture.png"}) {
        std::error_code ec;
        if (fs::exists(output / name, ec)) return output / name;
    }
    return {};
}

}  // namespace

const char* toString(Outcome o) {
    switch (o) {
        case Outcome::Processed:
            return "processed";
        case Outcome::Failed:
            return "failed";
        case Outcome::Skipped:
            return "skipped";
        case Outcome::Locked:
            return "locked";
        case Outcome::Broken:
            return "broken";
    }
    return "?";
}

Result<Shard> parseShard(const std::string& text) {
    const auto slash = text.find('/');
    try {
        if (slash == std::string::npos) throw std::invalid_argument("no slash");
        std::size_t a = 0, b = 0;
        const int k = std::stoi(text.substr(0, slash), &a);
        const int n = std::stoi(text.substr(slash + 1), &b);
        if (a != slash || b != text.size() - slash - 1 || n < 1 || k < 1 || k > n)
            throw std::invalid_argument("range");
        return Shard{k, n};
    } catch (const std::exception&) {
        return makeError("BadShard",
                         "--shard '" + text + "': expected K/N with 1 <= K <= N, e.g. 2/3");
    }
}

bool inShard(const std::string& sessionId, const Shard& shard) {
    if (shard.count <= 1) return true;
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a 64
    for (unsigned char c : sessionId) {
        h ^= c;
        h *= 1099511628211ull;
    }
    return static_cast<int>(h % static_cast<std::uint64_t>(shard.count)) == shard.index - 1;
}

std::optional<std::string> needsWork(const SessionInfo& s, const BatchOptions& o) {
    if (!o.sessionIds.empty() &&
        std::find(o.sessionIds.begin(), o.sessionIds.end(), s.id) == o.sessionIds.end())
        return std::nullopt;
    if (o.since && s.id.substr(0, 10) < *o.since) return std::nullopt;
    if (!inShard(s.id, o.shard)) return std::nullopt;
    if (s.state == SessionState::Incomplete) return std::nullopt;  // reported as broken
    const bool hasReport = !s.report.is_null();
    if (o.force) return std::string("forced");
    if (o.onlyMissing) return hasReport ? std::nullopt : std::optional<std::string>("no report");
    if (s.state == SessionState::Failed) return std::string("failed before");
    if (o.onlyFailed) return std::nullopt;
    if (s.state == SessionState::Captured) return std::string("not processed");
    const std::string version = jsonString(s.report, "pipeline_version");
    const std::string hash = jsonString(s.report, "config_hash");
    if (!o.pipelineVersion.empty() && version != o.pipelineVersion)
        return "pipeline " + version + " -> " + o.pipelineVersion;
    if (!o.configHash.empty() && hash != o.configHash) return std::string("config changed");
    return std::nullopt;
}

BatchRunner::BatchRunner(BatchOptions options, ProcessorFactory factory)
    : options_(std::move(options)), factory_(std::move(factory)) {
    if (options_.jobs <= 0) options_.jobs = std::max(1u, std::thread::hardware_concurrency());
    if (options_.reportDir.empty()) options_.reportDir = options_.root;
}

void BatchRunner::requestStop() {
    if (stop_.exchange(true)) abort_ = true;
}

void BatchRunner::log(const std::string& line) {
    if (options_.log)
        options_.log(line);
    else
        std::cerr << line << std::endl;
}

BatchSummary BatchRunner::run() {
    const auto start = Clock::now();
    SessionStore store(options_.root);
    BatchSummary summary;
    std::deque<SessionInfo> queue;
    for (SessionInfo& s : store.scan()) {
        if (!options_.sessionIds.empty() &&
            std::find(options_.sessionIds.begin(), options_.sessionIds.end(), s.id) ==
                options_.sessionIds.end())
            continue;
        if (!inShard(s.id, options_.shard)) continue;
        if (s.state == SessionState::Incomplete) {
            if (options_.since && s.id.substr(0, 10) < *options_.since) continue;
            summary.sessions.push_back(
                {s.id, Outcome::Broken, s.problem, "BrokenCapture", 0, {}, {}});
            continue;
        }
        if (needsWork(s, options_))
            queue.push_back(std::move(s));
        else
            summary.sessions.push_back(
                {s.id, Outcome::Skipped, s.report.is_null() ? "not selected" : "up to date", "",
                 0,
                 s.report.is_object() ? s.report.value("metrics", nlohmann::json())
                                      : nlohmann::json(),
                 findPreview(s.path / "output")});
    }
    const std::size_t total = queue.size();
    log("batch: " + std::to_string(total) + " session(s) to process, " +
        std::to_string(summary.sessions.size()) + " up to date or broken, " +
        std::to_string(options_.jobs) + " worker(s)");

    std::mutex mutex;
    std::size_t done = 0;
    auto lastLine = Clock::now();
    auto report = [&](const SessionResult& r) {
        std::lock_guard lock(mutex);
        summary.sessions.push_back(r);
        ++done;
        const double elapsed = secondsSince(start);
        const double eta = done ? elapsed / done * (total - done) : 0;
        if (options_.progressBar) {
            const int width = 30;
            const int filled = total ? static_cast<int>(width * done / total) : width;
            std::fprintf(stderr, "\r[%s%s] %zu/%zu  ETA %.0fs  %-40.40s",
                         std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(),
                         done, total, eta, r.id.c_str());
            if (done == total) std::fputc('\n', stderr);
        } else if (r.outcome != Outcome::Processed || secondsSince(lastLine) > 10 ||
                   done == total) {
            lastLine = Clock::now();
            std::ostringstream line;
            line << "batch: " << done << "/" << total << " " << r.id << " " << toString(r.outcome);
            if (!r.reason.empty())
                line << (r.outcome == Outcome::Processed ? " (selected: " + r.reason + ")"
                                                         : ": " + r.reason);
            line << " (" << std::fixed << std::setprecision(1) << r.seconds << " s, ETA "
                 << std::setprecision(0) << eta << " s)";
            log(line.str());
        }
    };

    auto worker = [&] {
        std::unique_ptr<SessionProcessor> processor;
        for (;;) {
            SessionInfo session;
            {
                std::lock_guard lock(mutex);
                if (queue.empty() || stop_) return;
                session = std::move(queue.front());
                queue.pop_front();
            }
            yieldToBooth(options_.boothBusyLock, stop_, [&](const std::string& line) {
                std::lock_guard lock(mutex);
                log(line);
            });
            if (stop_) {
                std::lock_guard lock(mutex);
                queue.push_front(std::move(session));
                return;
            }
            const auto t0 = Clock::now();
            SessionResult result{session.id, Outcome::Failed, "", "", 0, {}, {}};
            auto lock = SessionLock::tryAcquire(session.path);
            if (!lock) {
                result.outcome = Outcome::Locked;
                result.reason = "being processed by another runner";
                report(result);
                continue;
            }
            // Re-read under the lock: another runner may have finished it meanwhile.
            auto fresh = store.open(session.path.string());
            const auto why = fresh ? needsWork(*fresh, options_) : std::nullopt;
            if (!why) {
                result.outcome = Outcome::Skipped;
                result.reason = "done by another runner";
                report(result);
                continue;
            }
            if (!processor) {
                // A factory that cannot load its models must not take the process down from a
                // worker thread (std::terminate); the session fails with the reason instead.
                try {
                    processor = factory_();
                } catch (const std::exception& e) {
                    result.reason = std::string("cannot create the processor: ") + e.what();
                    result.errorCode = "ProcessorUnavailable";
                }
                if (!processor) {
                    if (result.reason.empty()) result.reason = "processor factory returned none";
                    result.seconds = secondsSince(t0);
                    report(result);
                    continue;
                }
            }
            auto staging = store.beginOutput(*fresh);
            if (!staging) {
                result.reason = staging.error().message;
                result.errorCode = staging.error().code;
                report(result);
                continue;
            }
            CancelToken cancel;
            cancel.deadline = Clock::now() + options_.sessionTimeout;
            cancel.abort = &abort_;
            Result<void> outcome = makeError("Internal", "processor did not run");
            try {
                outcome = processor->process(*fresh, *staging, cancel);
            } catch (const std::exception& e) {
                outcome = makeError("Internal", std::string("processing threw: ") + e.what());
            }
            const bool hadGood = fresh->state == SessionState::Processed;
            const bool hasReport = fs::exists(*staging / "report.json");
            if (outcome.ok() && hasReport) {
                if (auto p = store.publishOutput(*fresh, *staging); p.ok()) {
                    result.outcome = Outcome::Processed;
                    result.reason = *why;  // why it was selected: "not processed", ...
                } else {
                    result.reason = p.error().message;
                    result.errorCode = p.error().code;
                    store.abandonOutput(*staging);
                }
            } else {
                result.reason =
                    outcome.ok() ? "processor wrote no report.json" : outcome.error().message;
                result.errorCode = outcome.ok() ? "NoReport" : outcome.error().code;
                // Record the failure in the session, but never over earlier good outputs.
                if (!hadGood && hasReport)
                    store.publishOutput(*fresh, *staging);
                else
                    store.abandonOutput(*staging);
                if (hadGood) {
                    nlohmann::json note = {
                        {"error", {{"code", result.errorCode}, {"message", result.reason}}},
                        {"time", timestamp("%Y-%m-%dT%H:%M:%S%z")},
                        {"pipeline_version", options_.pipelineVersion}};
                    writeFileDurably(fresh->path / "last-batch-error.json", jsonText(note));
                }
            }
            if (auto after = store.open(fresh->path.string()); after.ok()) {
                result.metrics = after->report.is_object()
                                     ? after->report.value("metrics", nlohmann::json())
                                     : nlohmann::json();
                result.previewImage = findPreview(after->path / "output");
            }
            result.seconds = secondsSince(t0);
            report(result);
        }
    };
    std::vector<std::thread> workers;
    for (int i = 0; i < options_.jobs; ++i) workers.emplace_back(worker);
    for (auto& w : workers) w.join();
    summary.interrupted = stop_ && !queue.empty();
    if (options_.progressBar && done > 0 && done < total) std::fputc('\n', stderr);  // end bar

    for (const auto& r : summary.sessions) {
        switch (r.outcome) {
            case Outcome::Processed:
                ++summary.processed;
                break;
            case Outcome::Failed:
                ++summary.failed;
                break;
            case Outcome::Skipped:
                ++summary.skipped;
                break;
            case Outcome::Locked:
                ++summary.locked;
                break;
            case Outcome::Broken:
                ++summary.broken;
                break;
        }
    }
    summary.seconds = secondsSince(start);

    nlohmann::json j = {{"pipeline_version", options_.pipelineVersion},
                        {"config_hash", options_.configHash},
                        {"root", options_.root.string()},
                        {"shard", std::to_string(options_.shard.index) + "/" +
                                      std::to_string(options_.shard.count)},
                        {"seconds", summary.seconds},
                        {"interrupted", summary.interrupted},
                        {"left", queue.size()},
                        {"counts",
                         {{"processed", summary.processed},
                          {"failed", summary.failed},
                          {"skipped", summary.skipped},
                          {"locked", summary.locked},
                          {"broken", summary.broken}}},
                        {"sessions", nlohmann::json::array()}};
    for (const auto& r : summary.sessions)
        j["sessions"].push_back({{"id", r.id},
                                 {"outcome", toString(r.outcome)},
                                 {"reason", r.reason},
                                 {"error_code", r.errorCode},
                                 {"seconds", r.seconds},
                                 {"metrics", r.metrics}});
    std::error_code ec;
    fs::create_directories(options_.reportDir, ec);
    summary.summaryJson = options_.reportDir / ("batch-" + timestamp("%Y%m%d-%H%M%S") + ".json");
    if (auto w = writeFileDurably(summary.summaryJson, jsonText(j)); !w)
        log("batch: " + w.error().message);
    summary.galleryHtml = options_.reportDir / "index.html";
    if (auto g = writeGallery(summary.galleryHtml, summary); !g) log("batch: " + g.error().message);
    return summary;
}

Result<void> writeGallery(const fs::path& path, const BatchSummary& summary) {
    std::vector<const SessionResult*> order;
    for (const auto& r : summary.sessions) order.push_back(&r);
    auto rank = [](Outcome o) {
        switch (o) {
            case Outcome::Broken:
                return 0;
            case Outcome::Failed:
                return 1;
            case Outcome::Locked:
                return 2;
            case Outcome::Processed:
                return 3;
            case Outcome::Skipped:
                return 4;
        }
        return 5;
    };
    std::stable_sort(order.begin(), order.end(), [&](auto* a, auto* b) {
        return rank(a->outcome) != rank(b->outcome) ? rank(a->outcome) < rank(b->outcome)
                                                    : a->id < b->id;
    });
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
         "<title>headbooth batch report</title><style>"
         "body{font-family:sans-serif;margin:1.5em;background:#fafafa}"
         ".grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(260px,1fr));gap:12px}"
         ".card{background:#fff;border:1px solid #ddd;border-radius:6px;padding:8px}"
         ".failed,.broken{border-color:#c33;background:#fff4f4}.card img{width:100%}"
         ".id{font-family:monospace;font-size:90%}table{font-size:85%;width:100%}"
         "td{vertical-align:top;overflow-wrap:anywhere}.card div{overflow-wrap:anywhere}"
         "</style></head><body>\n";
    h << "<h1>headbooth batch report</h1>\n<p>" << summary.processed << " processed, "
      << summary.failed << " failed, " << summary.broken << " broken captures, " << summary.skipped
      << " up to date, " << summary.locked << " locked by another runner; " << std::fixed
      << std::setprecision(1) << summary.seconds << " s"
      << (summary.interrupted ? " (interrupted)" : "") << ".</p>\n<div class=\"grid\">\n";
    const fs::path base = path.parent_path();
    for (const SessionResult* r : order) {
        h << "<div class=\"card " << toString(r->outcome) << "\"><div class=\"id\">"
          << htmlEscape(r->id) << "</div><div><b>" << toString(r->outcome) << "</b>";
        if (!r->reason.empty())
            h << (r->outcome == Outcome::Processed ? " (selected: " : ": ")
              << htmlEscape(r->reason) << (r->outcome == Outcome::Processed ? ")" : "");
        h << "</div>";
        if (!r->previewImage.empty()) {
            std::error_code ec;
            const fs::path rel = fs::relative(r->previewImage, base, ec);
            h << "<img alt=\"preview of " << htmlEscape(r->id) << "\" src=\""
              << htmlEscape((ec ? r->previewImage : rel).generic_string()) << "\">";
        }
        if (r->metrics.is_object() && !r->metrics.empty()) {
            h << "<table>";
            for (const auto& [k, v] : r->metrics.items()) {
                const std::string text = metricText(v);
                if (!text.empty())
                    h << "<tr><td>" << htmlEscape(k) << "</td><td>" << htmlEscape(text)
                      << "</td></tr>";
            }
            h << "</table>";
        }
        h << "</div>\n";
    }
    h << "</div></body></html>\n";
    return writeFileDurably(path, h.str());
}

}  // namespace headbooth::booth
