#pragma once
// Helpers shared by the export tests: scratch directories, running the validator / xmllint, and a
// minimal independent .glb parser (so that conventions are checked without our own reader).

#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include "headbooth_test/paths.h"

namespace headbooth::test {

/// A fresh, empty directory under /tmp, removed when the test binary exits (unless
/// HEADBOOTH_KEEP_TEST_FILES is set, to look at the exports).
inline std::filesystem::path scratchDir(const std::string& name) {
    static std::vector<std::filesystem::path> dirs;
    static const bool registered = [] {
        std::atexit([] {
            if (std::getenv("HEADBOOTH_KEEP_TEST_FILES") != nullptr) return;
            std::error_code ec;
            for (const auto& d : dirs) std::filesystem::remove_all(d, ec);
        });
        return true;
    }();
    (void)registered;
    const auto dir = std::filesystem::temp_directory_path() /
                     ("headbooth_export_" + name + "_" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    dirs.push_back(dir);
    return dir;
}

struct CommandResult {
    int status = -1;
    std::string output;
};

/// Runs a shell command, capturing stdout+stderr.
inline CommandResult run(const std::string& command) {
    CommandResult r;
    FILE* p = ::popen((command + " 2>&1").c_str(), "r");
    if (p == nullptr) return r;
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
    const int st = ::pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

inline std::vector<std::uint8_t> readBytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The JSON and BIN chunks of a .glb (glTF 2.0 spec §4.4), parsed independently of tinygltf.
struct Glb {
    nlohmann::json json;
    std::vector<std::uint8_t> bin;

    /// Float component c of element i of accessor a (tightly packed float accessors only).
    float floatAt(int a, std::size_t i, int c) const {
        const auto& acc = json["accessors"][a];
        const auto& view = json["bufferViews"][acc["bufferView"].get<int>()];
        static const std::map<std::string, int> kComponents{
            {"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4}};
        const int comps = kComponents.at(acc["type"].get<std::string>());
        const std::size_t offset = view.value("byteOffset", 0) + acc.value("byteOffset", 0) +
                                   (i * comps + c) * sizeof(float);
        float f;
        std::memcpy(&f, bin.data() + offset, sizeof f);
        return f;
    }
};

inline Glb parseGlb(const std::vector<std::uint8_t>& bytes) {
    auto u32 = [&](std::size_t at) {
        std::uint32_t v;
        std::memcpy(&v, bytes.data() + at, 4);
        return v;
    };
    Glb g;
    if (bytes.size() < 20 || std::memcmp(bytes.data(), "glTF", 4) != 0) return g;
    const std::uint32_t jsonLen = u32(12);
    g.json = nlohmann::json::parse(bytes.begin() + 20, bytes.begin() + 20 + jsonLen);
    const std::size_t binAt = 20 + jsonLen;
    if (bytes.size() >= binAt + 8) {
        const std::uint32_t binLen = u32(binAt);
        g.bin.assign(bytes.begin() + binAt + 8, bytes.begin() + binAt + 8 + binLen);
    }
    return g;
}

}  // namespace headbooth::test
