#include "daemon_impl.h"

#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>

#include "headbooth/config/version.h"

namespace headbooth::booth::detail {

namespace {

Result<std::vector<std::uint8_t>> readBytes(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    if (!in) return makeError(Errc::WriteFailed, p.string() + ": cannot read back");
    return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

void Daemon::captureJob(std::uint64_t minFree) {
    if (auto d = diskSpace(store_.root()); d && d->freeBytes < minFree) {
        const std::string msg = "storage full: " + std::to_string(d->freeBytes >> 20) +
                                " MiB free, below storage.retention.min_free";
        loop_.post([this, msg] {
            ++capturesFailed_;
            diskFull_ = true;
            dispatch(event::CaptureFailed{Errc::DiskFull, msg});
        });
        return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto pair = capture_.rig->capture();
    if (!pair) {
        const Error e = pair.error();
        logger().warn("capture failed: {}: {}", errcName(e.code), e.message);
        loop_.post([this, e] {
            ++capturesFailed_;
            if (isCameraError(e.code)) ++cameraFaults_[errcName(e.code)];
            dispatch(event::CaptureFailed{e.code, e.message});
        });
        if (isCameraError(e.code)) recoverCameras(errcName(e.code) + ": " + e.message);
        return;
    }
    auto session = storeCapture(*pair);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!session) {
        const Error e = session.error();
        logger().error("storing the capture failed: {}: {}", errcName(e.code), e.message);
        loop_.post([this, e] {
            ++capturesFailed_;
            if (e.code == Errc::DiskFull) diskFull_ = true;
            dispatch(event::CaptureFailed{e.code, e.message});
        });
        return;
    }
    logger().info("captured session {} in {:.2f} s ({} flash attempt{})", session->id, seconds,
                  pair->attempts, pair->attempts == 1 ? "" : "s");
    loop_.post([this, id = session->id] {
        ++capturesOk_;
        dispatch(event::CaptureDone{id});
    });
}

Result<SessionInfo> Daemon::storeCapture(const capture::CapturePair& pair) {
    // writeCapture encodes the images and the capture.json metadata; SessionStore::create then
    // makes them durable under the session's final name. The scratch directory lives on the
    // same file system, hidden inside .incoming (removed by the store's crash recovery).
    const fs::path scratch =
        store_.root() / ".incoming" /
        (".encode-" + std::to_string(::getpid()) + "-" + std::to_string(encodeCounter_++));
    std::error_code ec;
    fs::remove_all(scratch, ec);
    struct Cleanup {
        fs::path p;
        ~Cleanup() {
            std::error_code e;
            fs::remove_all(p, e);
        }
    } cleanup{scratch};
    if (auto r = capture::writeCapture(scratch.string(), pair); !r) {
        const auto d = diskSpace(store_.root());
        const bool full = d && d->freeBytes < (1u << 20) * 16;
        return makeError(full ? Errc::DiskFull : Errc::WriteFailed, r.error().message);
    }
    std::ifstream in(scratch / "capture.json");
    auto meta = nlohmann::json::parse(in, nullptr, false);
    if (meta.is_discarded() || !meta.is_object())
        return makeError(Errc::WriteFailed, "capture.json written by the rig is unreadable");
    std::vector<RawFile> files;
    for (const auto& e : fs::directory_iterator(scratch, ec)) {
        const std::string name = e.path().filename().string();
        if (name == "capture.json" || name.empty() || name[0] == '.') continue;
        auto bytes = readBytes(e.path());
        if (!bytes) return bytes.error();
        files.push_back({name, std::move(*bytes)});
    }
    std::sort(files.begin(), files.end(),
              [](const RawFile& a, const RawFile& b) { return a.name < b.name; });
    // "images" (docs/report.md "Session input"): which stored file is which view.
    nlohmann::json images = nlohmann::json::object();
    if (meta.contains("views") && meta["views"].is_object())
        for (const auto& [role, v] : meta["views"].items()) {
            if (v.contains("image")) images[role] = v["image"];
            if (v.contains("ambient")) images[role + "_ambient"] = v["ambient"];
        }
    meta["images"] = images;
    meta["booth"] = {{"daemon_version", versionString()}, {"config_hash", fullConfigHash(cfg_)}};
    return store_.create(files, std::move(meta));
}

}  // namespace headbooth::booth::detail
