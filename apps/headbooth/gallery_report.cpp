// summary.json and index.html of `headbooth gallery` (gallery.h).
#include <algorithm>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>

#include "gallery.h"
#include "headbooth/pipeline/pipeline.h"

namespace headbooth::cli::gallery {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string escape(const std::string& s) {
    static const std::map<char, const char*> kEntities{
        {'&', "&amp;"}, {'<', "&lt;"}, {'>', "&gt;"}, {'"', "&quot;"}, {'\'', "&#39;"}};
    std::string out;
    for (char c : s) {
        const auto it = kEntities.find(c);
        if (it == kEntities.end())
            out += c;
        else
            out += it->second;
    }
    return out;
}

json orNull(const std::string& s) {
    return s.empty() ? json(nullptr) : json(s);
}

/// Failures first, grouped by error code, then by id.
std::vector<const Outcome*> displayOrder(const std::vector<Outcome>& outcomes) {
    std::vector<const Outcome*> order;
    for (const auto& o : outcomes) order.push_back(&o);
    std::stable_sort(order.begin(), order.end(), [](const Outcome* a, const Outcome* b) {
        if (a->ok != b->ok) return !a->ok;
        if (a->errorCode != b->errorCode) return a->errorCode < b->errorCode;
        return a->pair->id < b->pair->id;
    });
    return order;
}

std::string ms(const json& timings, const char* key) {
    if (!timings.contains(key) || !timings[key].is_number()) return {};
    std::ostringstream s;
    s << key << " " << std::fixed << std::setprecision(0) << timings[key].get<double>() << " ms";
    return s.str();
}

const char* kStyle =
    "body{font-family:sans-serif;margin:1em 1.5em;background:#f4f4f4;color:#222}"
    "h1{font-size:140%;margin:.2em 0}.counts span{display:inline-block;margin:0 .4em .3em 0;"
    "padding:.15em .5em;border-radius:4px;background:#ddd}.counts .bad{background:#f3caca}"
    ".counts .good{background:#cbe8c8}.counts "
    "a{color:inherit;text-decoration:none}.card{background:#fff;border:1px solid #ccc;"
    "border-left:8px solid #3a3;border-radius:6px;margin:0 0 14px;padding:8px 10px}"
    ".card.failed{border-left-color:#c22;background:#fff6f6}.card.warned{border-left-color:#d90}"
    ".head{font-size:115%}.id{font-family:monospace;font-weight:bold}.code{font-weight:bold;"
    "color:#a00}.msg{margin:.25em 0;overflow-wrap:anywhere}.warn{color:#850;margin:.1em 0;"
    "font-size:90%}.meta{color:#666;font-size:85%}.imgs{display:flex;gap:8px;flex-wrap:wrap;"
    "margin-top:6px}.imgs figure{margin:0;flex:1 1 380px;max-width:49%}.imgs img{width:100%;"
    "border:1px solid #bbb}.imgs figure.tt{flex-basis:100%;max-width:60%}"
    "figcaption{font-size:80%;color:#555}";

}  // namespace

json summaryJson(const RunInfo& info, const std::vector<Outcome>& outcomes) {
    json pairs = json::array();
    std::map<std::string, int> byCode;
    int ok = 0;
    for (const Outcome* o : displayOrder(outcomes)) {
        ok += o->ok;
        if (!o->ok) ++byCode[o->errorCode];
        json error = nullptr;
        if (!o->ok)
            error = {{"code", o->errorCode},
                     {"message", o->errorMessage},
                     {"stage", orNull(o->errorStage)}};
        pairs.push_back({{"id", o->pair->id},
                         {"front", o->pair->inputs.front},
                         {"profile", o->pair->inputs.profile},
                         {"profile_side", orNull(o->profileSide)},
                         {"profile_side_from", orNull(o->pair->sideFrom)},
                         {"outcome", o->ok ? "ok" : "failed"},
                         {"error", error},
                         {"warnings", o->warnings},
                         {"timings_ms", o->timings},
                         {"files",
                          {{"overlay_front", orNull(o->overlayFront)},
                           {"overlay_profile", orNull(o->overlayProfile)},
                           {"turntable", orNull(o->turntable)},
                           {"report", orNull(o->report)}}}});
    }
    return {{"format", "headbooth-gallery/1"},
            {"pipeline_version", pipeline::pipelineVersion()},
            {"mode", info.mode},
            {"pairs_dir", info.pairsDir},
            {"wrong_side", info.wrongSide},
            {"jobs", info.jobs},
            {"seconds", info.seconds},
            {"counts",
             {{"pairs", outcomes.size()},
              {"ok", ok},
              {"failed", int(outcomes.size()) - ok},
              {"by_error", byCode}}},
            {"pairs", pairs}};
}

Result<void> writeHtml(const fs::path& dir, const RunInfo& info,
                       const std::vector<Outcome>& outcomes) {
    const json summary = summaryJson(info, outcomes);
    const json& counts = summary["counts"];
    std::ostringstream h;
    h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
      << "<title>headbooth gallery</title><style>" << kStyle << "</style></head><body>\n"
      << "<h1>headbooth gallery: " << counts["ok"].get<int>() << " of "
      << counts["pairs"].get<int>() << " pairs passed " << escape(info.mode) << "</h1>\n"
      << "<p class=\"meta\">" << escape(info.pairsDir)
      << (info.wrongSide ? ", profile side deliberately wrong" : "") << "; " << info.jobs
      << " jobs, " << std::fixed << std::setprecision(1) << info.seconds << " s; "
      << escape(pipeline::pipelineVersion()) << "</p>\n<p class=\"counts\">"
      << "<a href=\"#ok\"><span class=\"good\">ok " << counts["ok"].get<int>() << "</span></a>";
    for (const auto& [code, n] : counts["by_error"].items())
        h << "<a href=\"#" << escape(code) << "\"><span class=\"bad\">" << escape(code) << " "
          << n.get<int>() << "</span></a>";
    h << "</p>\n";
    auto figure = [&](const std::string& file, const std::string& caption, const char* cls) {
        if (file.empty()) return;
        h << "<figure class=\"" << cls << "\"><a href=\"" << escape(file) << "\"><img src=\""
          << escape(file) << "\" alt=\"" << escape(caption) << "\" loading=\"lazy\"></a>"
          << "<figcaption>" << escape(caption) << "</figcaption></figure>";
    };
    std::string group = "-";  // the first card of each outcome is the target of its count
    for (const Outcome* o : displayOrder(outcomes)) {
        const char* cls = !o->ok ? "failed" : o->warnings.empty() ? "ok" : "warned";
        const std::string key = o->ok ? "ok" : o->errorCode;
        h << "<div class=\"card " << cls << "\"";
        if (key != group) h << " id=\"" << escape(key) << "\"";
        group = key;
        h << "><div class=\"head\"><span class=\"id\">" << escape(o->pair->id)
          << "</span> &mdash; ";
        if (o->ok)
            h << "<b>ok</b>";
        else
            h << "<span class=\"code\">" << escape(o->errorCode) << "</span>"
              << (o->errorStage.empty() ? "" : " at " + escape(o->errorStage));
        h << "</div>";
        if (!o->ok) h << "<div class=\"msg\">" << escape(o->errorMessage) << "</div>";
        for (const auto& w : o->warnings)
            h << "<div class=\"warn\">warning <b>" << escape(w.value("code", ""))
              << "</b>: " << escape(w.value("message", "")) << "</div>";
        std::string meta = "profile side " + (o->profileSide.empty() ? "?" : o->profileSide);
        if (!o->pair->sideFrom.empty()) meta += " (from " + o->pair->sideFrom + ")";
        for (const char* k : {"detect", "fit", "texture", "total"})
            if (const std::string t = ms(o->timings, k); !t.empty()) meta += "; " + t;
        h << "<div class=\"meta\">" << escape(meta) << "; " << escape(o->pair->inputs.front)
          << " + " << escape(o->pair->inputs.profile);
        if (!o->report.empty()) h << "; <a href=\"" << escape(o->report) << "\">report.json</a>";
        h << "</div><div class=\"imgs\">";
        figure(o->overlayFront, "front", "ov");
        figure(o->overlayProfile, "profile", "ov");
        figure(o->turntable, "turntable", "tt");
        h << "</div></div>\n";
    }
    h << "</body></html>\n";
    return writeText(dir / "index.html", h.str());
}

Result<void> writeText(const fs::path& path, const std::string& text) {
    const fs::path tmp = path.string() + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        f.close();
        if (!f) return makeError(Errc::WriteFailed, path.string() + ": cannot write");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) return makeError(Errc::WriteFailed, path.string() + ": " + ec.message());
    return {};
}

}  // namespace headbooth::cli::gallery
