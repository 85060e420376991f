// Fuzzes the config loader with arbitrary bytes as a TOML file. Properties checked:
//  - loading never crashes, leaks or hits UB: it returns a Config or throws ConfigError;
//  - a successful load dumps to TOML that loads back and dumps to the same text;
//  - duration and size parsing of the raw bytes round-trips through the canonical format.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "headbooth/config/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    namespace cfg = headbooth::config;
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const cfg::Loaded loaded = cfg::loadString(text, "fuzz.toml");
        const std::string dumped = cfg::dump(loaded.config);
        const cfg::Loaded again = cfg::loadString(dumped, "dump.toml");
        if (cfg::dump(again.config) != dumped) std::abort();
    } catch (const cfg::ConfigError& e) {
        if (e.issues().empty()) std::abort();  // an error must say what is wrong
    }
    if (size <= 64) {
        if (auto d = cfg::parseDuration(text))
            if (cfg::parseDuration(cfg::formatDuration(*d)) != d) std::abort();
        if (auto s = cfg::parseByteSize(text))
            if (cfg::parseByteSize(cfg::formatByteSize(*s)) != s) std::abort();
    }
    return 0;
}
