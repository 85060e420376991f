// A scratch directory for one test process.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

namespace headbooth::test {

/// `<temp dir>/<prefix><pid>`, created on construction and removed with its contents on
/// destruction (unless HEADBOOTH_KEEP_TEST_FILES is set, to look at what a test wrote). ctest runs
/// every test case as its own process, so a directory a test binary keeps in a function-local
/// static must go with the process, or each run leaves one behind per case.
class ScratchDir {
public:
    explicit ScratchDir(const std::string& prefix)
        : path_(std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()))) {
        std::filesystem::create_directories(path_);
    }
    ~ScratchDir() {
        if (std::getenv("HEADBOOTH_KEEP_TEST_FILES") != nullptr) return;
        std::error_code ec;
        std::filesystem::remove_all(path_, ec);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::filesystem::path& path() const { return path_; }

private:
    std::filesystem::path path_;
};

}  // namespace headbooth::test
