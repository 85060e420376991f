// Where a test finds the source tree, the build tree and the CLI.
//
// CTest sets HEADBOOTH_SOURCE_DIR, HEADBOOTH_BINARY_DIR and HEADBOOTH_CLI in every test's
// environment (tests/cmake/HeadboothTest.cmake). A test binary run by hand finds the build tree
// from its own location (every test binary lives in <build>/tests/) and the source tree from that
// build tree's CMakeCache.txt. No absolute path is compiled in, so an object file is the same in
// every clone and the compiler cache serves all of them.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace headbooth::test {

inline std::filesystem::path binaryDir() {
    if (const char* e = std::getenv("HEADBOOTH_BINARY_DIR"); e != nullptr && *e != '\0') return e;
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::filesystem::current_path() : exe.parent_path().parent_path();
}

inline std::filesystem::path sourceDir() {
    if (const char* e = std::getenv("HEADBOOTH_SOURCE_DIR"); e != nullptr && *e != '\0') return e;
    std::ifstream cache(binaryDir() / "CMakeCache.txt");
    const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
    for (std::string line; std::getline(cache, line);)
        if (line.rfind(key, 0) == 0) return line.substr(key.size());
    return std::filesystem::current_path();
}

/// The `headbooth` CLI of this build, or $HEADBOOTH_CLI.
inline std::string cliPath() {
    if (const char* e = std::getenv("HEADBOOTH_CLI"); e != nullptr && *e != '\0') return e;
    return (binaryDir() / "bin" / "headbooth").string();
}

}  // namespace headbooth::test
