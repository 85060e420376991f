#include "headbooth/errc.h"

#include <array>
#include <ostream>

#include <nlohmann/json.hpp>

namespace headbooth {

namespace {

constexpr Errc kAll[] = {
#define HEADBOOTH_ERRC_VALUE(name) Errc::name,
    HEADBOOTH_ERROR_CODES(HEADBOOTH_ERRC_VALUE)
#undef HEADBOOTH_ERRC_VALUE
};

const std::array<std::string, std::size(kAll)>& names() {
    static const std::array<std::string, std::size(kAll)> n = {
#define HEADBOOTH_ERRC_NAME(name) #name,
        HEADBOOTH_ERROR_CODES(HEADBOOTH_ERRC_NAME)
#undef HEADBOOTH_ERRC_NAME
    };
    return n;
}

}  // namespace

const std::string& errcName(Errc code) {
    return names()[static_cast<std::size_t>(code)];
}

std::optional<Errc> errcFromName(std::string_view name) {
    for (Errc c : kAll)
        if (errcName(c) == name) return c;
    return std::nullopt;
}

std::span<const Errc> allErrcs() {
    return kAll;
}

std::ostream& operator<<(std::ostream& os, Errc code) {
    return os << errcName(code);
}

void to_json(nlohmann::json& j, Errc code) {
    j = errcName(code);
}

void from_json(const nlohmann::json& j, Errc& code) {
    const auto c = errcFromName(j.get<std::string>());
    if (!c) throw nlohmann::json::type_error::create(302, "unknown error code " + j.dump(), &j);
    code = *c;
}

}  // namespace headbooth
