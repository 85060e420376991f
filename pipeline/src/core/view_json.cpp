#include "headbooth/pipeline/core/view_json.h"

namespace headbooth::pipeline::core {

nlohmann::json toJson(const View& v) {
    nlohmann::json R = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) R.push_back({v.R(r, 0), v.R(r, 1), v.R(r, 2)});
    nlohmann::json P = nlohmann::json::array();
    const auto pm = v.projectionMatrix();
    for (int r = 0; r < 3; ++r) P.push_back({pm(r, 0), pm(r, 1), pm(r, 2), pm(r, 3)});
    return {{"name", v.name},       {"width", v.width},     {"height", v.height},
            {"projection", toString(v.projection)},         {"R", R},
            {"t", {v.t.x(), v.t.y(), v.t.z()}},             {"scale", v.scale},
            {"fx", v.fx},           {"fy", v.fy},           {"cx", v.cx},
            {"cy", v.cy},           {"P", P}};
}

Result<View> viewFromJson(const nlohmann::json& j) {
    try {
        View v;
        v.name = j.value("name", "");
        v.width = j.at("width").get<int>();
        v.height = j.at("height").get<int>();
        const std::string proj = j.at("projection").get<std::string>();
        if (proj == "orthographic")
            v.projection = Projection::Orthographic;
        else if (proj == "pinhole")
            v.projection = Projection::Pinhole;
        else
            return makeError(Errc::BadView,
                             "view '" + v.name + "': unknown projection '" + proj + "'");
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) v.R(r, c) = j.at("R").at(r).at(c).get<double>();
        for (int k = 0; k < 3; ++k) v.t[k] = j.at("t").at(k).get<double>();
        v.scale = j.value("scale", 1.0);
        v.fx = j.value("fx", 1.0);
        v.fy = j.value("fy", 1.0);
        v.cx = j.value("cx", 0.0);
        v.cy = j.value("cy", 0.0);
        if (v.width <= 0 || v.height <= 0)
            return makeError(Errc::BadView, "view '" + v.name + "': image size must be positive");
        return v;
    } catch (const nlohmann::json::exception& e) {
        return makeError(Errc::BadView, std::string("view JSON: ") + e.what());
    }
}

}  // namespace headbooth::pipeline::core
