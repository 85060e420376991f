// Photo pairs from a fixture or session directory (pair_inputs.h).
#include "pair_inputs.h"

#include <fstream>

namespace headbooth::cli {

namespace fs = std::filesystem;
namespace core = pipeline::core;
using json = nlohmann::json;

std::optional<json> readJson(const fs::path& path, std::string& problem) {
    std::ifstream f(path);
    if (!f) {
        problem = path.string() + ": cannot open";
        return std::nullopt;
    }
    try {
        return json::parse(f);
    } catch (const std::exception& e) {
        problem = path.string() + ": not valid JSON (" + e.what() + ")";
        return std::nullopt;
    }
}

std::optional<Error> inputsFromDirectory(const fs::path& dir, const char* file,
                                         pipeline::PipelineInputs& in) {
    std::string problem;
    auto j = readJson(dir / file, problem);
    if (!j) return makeError(Errc::BadInput, problem);
    if (!j->contains("images") || !(*j)["images"].is_object())
        return makeError(Errc::BadInput, (dir / file).string() +
                                             ": no \"images\" object naming the "
                                             "front and profile files");
    const json& im = (*j)["images"];
    auto path = [&](const char* key) -> std::string {
        if (!im.contains(key) || !im[key].is_string()) return {};
        return (dir / im[key].get<std::string>()).string();
    };
    in.front = path("front");
    in.profile = path("profile");
    in.profileAlt = path("profile_alt");
    in.frontAmbient = path("front_ambient");
    in.profileAmbient = path("profile_ambient");
    if (in.front.empty() || in.profile.empty())
        return makeError(
            Errc::BadInput,
            (dir / file).string() + ": \"images\" must name both \"front\" and \"profile\"");
    if (j->contains("profile_side")) {
        const auto s = (*j)["profile_side"];
        if (s == "left")
            in.profileSide = core::ProfileSide::Left;
        else if (s == "right")
            in.profileSide = core::ProfileSide::Right;
        else
            return makeError(
                Errc::BadInput,
                (dir / file).string() + ": \"profile_side\" must be \"left\" or \"right\"");
    }
    return std::nullopt;
}

}  // namespace headbooth::cli
