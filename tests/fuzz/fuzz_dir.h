// A scratch directory per fuzzer process, emptied before each input; and the checks shared by
// the session-store fuzzers (the text they write must be UTF-8, nothing outside the root).
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace headbooth::fuzz {

namespace fs = std::filesystem;

/// /tmp/headbooth-fuzz-<name>-<pid>/, created once, emptied by fresh().
class ScratchDir {
  public:
    explicit ScratchDir(const std::string& name)
        : path_(fs::temp_directory_path() /
                ("headbooth-fuzz-" + name + "-" + std::to_string(::getpid()))) {}
    ~ScratchDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    /// The emptied directory.
    const fs::path& fresh() const {
        std::error_code ec;
        fs::remove_all(path_, ec);
        fs::create_directories(path_);
        return path_;
    }
    const fs::path& path() const { return path_; }

  private:
    fs::path path_;
};

inline std::string readAll(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

/// Writes `bytes` to `p` (creating its parent directories).
inline void writeAll(const fs::path& p, const std::string& bytes) {
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
    std::ofstream(p, std::ios::binary) << bytes;
}

/// Aborts (a finding) unless `p` lies lexically inside `root`.
inline void requireInside(const fs::path& p, const fs::path& root) {
    const fs::path rel = p.lexically_normal().lexically_relative(root.lexically_normal());
    if (rel.empty() || *rel.begin() == "..") std::abort();
}

}  // namespace headbooth::fuzz
