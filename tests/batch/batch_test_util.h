// Helpers shared by the batch tests: the CLI under test, whole-file reads, the browser used for
// the gallery check, and the newest batch summary in a report directory.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include "headbooth_test/paths.h"

namespace headbooth::booth::test {

/// `headbooth` of this build, or $HEADBOOTH_CLI.
inline std::string cliPath() {
    if (const char* p = std::getenv("HEADBOOTH_CLI")) return p;
    return (headbooth::test::binaryDir() / "bin/headbooth").string();
}

inline std::string readText(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

inline std::vector<std::uint8_t> readBytes(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

struct CliResult {
    int status = -1;  ///< exit status; 128 + signal when killed (134 = SIGABRT), -1 unknown
    std::string out, err;
};

/// `headbooth ARGS` (ARGS already quoted for the shell) under `timeout`, stdout and stderr
/// kept apart (stderr through a file in `scratch`, which must exist; dropped when empty).
inline CliResult runCli(const std::string& args, const std::filesystem::path& scratch,
                        int timeoutSeconds = 120) {
    CliResult r;
    const std::filesystem::path errFile =
        scratch.empty() ? std::filesystem::path("/dev/null") : scratch / "cli-stderr.txt";
    const std::string cmd = "timeout " + std::to_string(timeoutSeconds) + " '" + cliPath() +
                            "' " + args + " 2>'" + errFile.string() + "'";
    FILE* f = ::popen(cmd.c_str(), "r");
    if (!f) return r;
    char buf[4096];
    for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, f)) > 0;) r.out.append(buf, n);
    const int st = ::pclose(f);
    // The shell reports a child killed by signal S as 128 + S.
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    if (!scratch.empty()) r.err = readText(errFile);
    return r;
}

/// Debian's chromium (scripts/deps/batch.txt), or empty when it is not installed.
inline std::string findChromium() {
    for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"})
        if (::access(p, X_OK) == 0) return p;
    return {};
}

/// The newest batch-*.json in `dir` (the names sort by time); null when there is none or it
/// does not parse.
inline nlohmann::json latestSummary(const std::filesystem::path& dir) {
    std::error_code ec;
    std::filesystem::path best;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec))
        if (e.path().filename().string().rfind("batch-", 0) == 0 &&
            e.path().extension() == ".json" && (best.empty() || e.path() > best))
            best = e.path();
    if (best.empty()) return {};
    return nlohmann::json::parse(readText(best), nullptr, false);
}

}  // namespace headbooth::booth::test
