// The pairs of a gallery folder (gallery.h, docs/cli.md "Gallery").
#include <algorithm>
#include <cctype>
#include <map>
#include <optional>

#include "gallery.h"
#include "pair_inputs.h"

namespace headbooth::cli::gallery {

namespace {

namespace fs = std::filesystem;
namespace core = pipeline::core;

std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

bool isPhoto(const fs::path& p) {
    const std::string e = lower(p.extension().string());
    return e == ".jpg" || e == ".jpeg" || e == ".png";
}

/// Output-folder name of a pair id: '/' and anything unusual become '_'.
std::string slugOf(const std::string& id) {
    std::string s;
    for (char c : id)
        s += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.' ? c
                                                                                             : '_';
    return s;
}

Pair makePair(const std::string& id) {
    Pair p;
    p.id = id;
    p.slug = slugOf(id);
    return p;
}

/// "profile_side" of the folder's pair.json: nullopt when there is no such file; `problem` set
/// when it is malformed.
std::optional<core::ProfileSide> pairJsonSide(const fs::path& dir, std::string& problem) {
    if (!fs::exists(dir / "pair.json")) return std::nullopt;
    auto j = readJson(dir / "pair.json", problem);
    if (!j) return std::nullopt;
    const auto s = j->is_object() ? j->value("profile_side", std::string()) : std::string();
    if (s == "left") return core::ProfileSide::Left;
    if (s == "right") return core::ProfileSide::Right;
    problem = (dir / "pair.json").string() + ": \"profile_side\" must be \"left\" or \"right\"";
    return std::nullopt;
}

/// The naming rule: front<S> with left<S>, right<S> and profile<S>.
void pairsByName(const fs::path& dir, const std::string& folder, std::vector<Pair>& out) {
    // stem (lower case) → file
    std::map<std::string, fs::path> photos;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && isPhoto(e.path()))
            photos.emplace(lower(e.path().stem().string()), e.path());
    std::string sideProblem;
    const auto jsonSide = pairJsonSide(dir, sideProblem);
    const std::string prefix = folder.empty() ? "" : folder + "/";
    for (const auto& [stem, front] : photos) {
        if (stem.rfind("front", 0) != 0) continue;
        const std::string suffix = stem.substr(5);
        for (const char* kind : {"left", "right", "profile"}) {
            const auto it = photos.find(kind + suffix);
            if (it == photos.end()) continue;
            Pair p = makePair(prefix + front.stem().string() + "+" + it->second.stem().string());
            p.inputs.front = front.string();
            p.inputs.profile = it->second.string();
            if (kind == std::string("left")) {
                p.inputs.profileSide = core::ProfileSide::Left;
                p.sideFrom = "file name";
            } else if (kind == std::string("right")) {
                p.inputs.profileSide = core::ProfileSide::Right;
                p.sideFrom = "file name";
            } else if (!sideProblem.empty()) {
                p.problem = sideProblem;
            } else if (jsonSide) {
                p.inputs.profileSide = jsonSide;
                p.sideFrom = "pair.json";
            }
            out.push_back(std::move(p));
        }
    }
}

void pairsOfFolder(const fs::path& dir, const std::string& folder, std::vector<Pair>& out) {
    for (const char* file : {"fixture.json", "capture.json"}) {
        if (!fs::exists(dir / file)) continue;
        Pair p = makePair(folder.empty() ? dir.filename().string() : folder);
        if (auto e = inputsFromDirectory(dir, file, p.inputs)) p.problem = e->message;
        p.sideFrom = p.inputs.profileSide ? file : "";
        out.push_back(std::move(p));
        return;
    }
    pairsByName(dir, folder, out);
}

}  // namespace

std::vector<Pair> findPairs(const fs::path& root) {
    std::vector<Pair> out;
    pairsOfFolder(root, "", out);
    std::vector<fs::path> subs;
    for (const auto& e : fs::directory_iterator(root))
        if (e.is_directory() && e.path().filename().string()[0] != '.') subs.push_back(e.path());
    std::sort(subs.begin(), subs.end());
    for (const auto& d : subs) pairsOfFolder(d, d.filename().string(), out);
    return out;
}

}  // namespace headbooth::cli::gallery
