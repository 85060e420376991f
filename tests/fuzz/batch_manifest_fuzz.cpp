// Fuzzes what `headbooth batch` reads from a session: the input is split at the first "\n--\n"
// into capture.json and (if present) output/report.json of one session, whose directory name
// is taken from the first bytes (any bytes but '/' and NUL). A batch run over that root (one
// worker, a processor that succeeds or fails by the input's last byte) must never crash or
// throw, and must write a summary JSON that parses and a gallery that is valid UTF-8, counting
// the session exactly once.
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "fuzz_dir.h"
#include "headbooth/booth/batch.h"
#include "headbooth/utf8.h"

namespace {

using namespace headbooth;
using namespace headbooth::booth;

class FuzzProcessor : public SessionProcessor {
  public:
    explicit FuzzProcessor(bool fail) : fail_(fail) {}
    Result<void> process(const SessionInfo& s, const fs::path& out, const CancelToken&) override {
        nlohmann::json report = {{"pipeline_version", "v"}, {"config_hash", "h"},
                                 {"session_id", s.id}, {"metrics", {{"n", 1}}}};
        report["error"] = fail_ ? nlohmann::json{{"code", "NoFace"}, {"message", s.problem + s.id}}
                                : nlohmann::json();
        fuzz::writeAll(out / "report.json",
                       report.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
        if (fail_) return makeError("NoFace", "fuzz failure of " + s.id);
        return {};
    }

  private:
    bool fail_;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fuzz::ScratchDir scratch("batch-manifest");
    const std::string_view input(reinterpret_cast<const char*>(data), size);
    const fs::path& dir = scratch.fresh();
    const fs::path root = dir / "sessions";

    std::string name = "120000-";
    for (char c : input.substr(0, 8))
        if (c != '/' && c != '\0') name += c;
    const std::size_t cut = input.find("\n--\n");
    const std::string capture(input.substr(0, cut));
    const fs::path session = root / "2026-12-24" / name;
    fuzz::writeAll(session / "capture.json", capture);
    fuzz::writeAll(session / "front.png", "abc");
    if (cut != std::string_view::npos)
        fuzz::writeAll(session / "output" / "report.json", std::string(input.substr(cut + 4)));

    BatchOptions o;
    o.root = root;
    o.jobs = 1;
    o.pipelineVersion = "v";
    o.configHash = "h";
    o.reportDir = dir / "reports";
    o.log = [](const std::string&) {};
    const bool fail = size > 0 && (data[size - 1] & 1);
    BatchRunner runner(o, [fail] { return std::make_unique<FuzzProcessor>(fail); });
    const BatchSummary summary = runner.run();

    if (summary.sessions.size() != 1) std::abort();
    if (summary.processed + summary.failed + summary.skipped + summary.locked + summary.broken != 1)
        std::abort();
    const std::string json = fuzz::readAll(summary.summaryJson);
    const auto j = nlohmann::json::parse(json, nullptr, false);
    if (j.is_discarded() || j["sessions"].size() != 1) std::abort();
    if (firstInvalidUtf8(fuzz::readAll(summary.galleryHtml)) != std::string::npos) std::abort();
    for (const auto& r : summary.sessions)
        if (!r.previewImage.empty()) fuzz::requireInside(r.previewImage, root);
    return 0;
}
