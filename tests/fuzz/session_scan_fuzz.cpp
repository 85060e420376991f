// Fuzzes the session store's scan over a sessions root the input builds: a sequence of records
// (kind byte, name length byte, name, content length byte, content) creating directories,
// files, symbolic links (content = target, absolute or relative), FIFOs, or going back up.
// Beside the root lies a directory the root's links may point into. The scan, opening each
// session found, and retention must never crash, hang (FIFOs), report a session outside the
// root, or change anything outside it.
#include <sys/stat.h>

#include <cstdint>
#include <cstdlib>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_dir.h"
#include "headbooth/booth/session_store.h"

namespace {

using namespace headbooth;
using namespace headbooth::booth;

/// Every path under `dir` with its type and size.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
    std::map<std::string, std::string> out;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
        struct stat st {};
        ::lstat(it->path().c_str(), &st);
        out[it->path().string()] = std::to_string(st.st_mode) + ":" + std::to_string(st.st_size);
    }
    return out;
}

class Reader {
  public:
    explicit Reader(std::string_view s) : s_(s) {}
    bool more() const { return i_ < s_.size(); }
    unsigned byte() { return more() ? static_cast<unsigned char>(s_[i_++]) : 0; }
    std::string text(std::size_t maxLen) {
        const std::size_t n = std::min<std::size_t>(byte() % (maxLen + 1), s_.size() - i_);
        std::string t(s_.substr(i_, n));
        i_ += n;
        return t;
    }

  private:
    std::string_view s_;
    std::size_t i_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const fuzz::ScratchDir scratch("session-scan");
    const fs::path& dir = scratch.fresh();
    const fs::path root = dir / "sessions";
    const fs::path outside = dir / "elsewhere";
    fuzz::writeAll(outside / "sess" / "capture.json", R"({"files":[{"name":"f","bytes":1}]})");
    fuzz::writeAll(outside / "sess" / "f", "x");
    fuzz::writeAll(outside / "sess" / "output" / "report.json", R"({"error":null})");
    fuzz::writeAll(outside / "secret", "x");
    fs::create_directories(root);
    const auto before = snapshot(outside);

    Reader in(std::string_view(reinterpret_cast<const char*>(data), size));
    std::vector<fs::path> stack{root};
    for (int records = 0; in.more() && records < 64; ++records) {
        const unsigned kind = in.byte() % 5;
        std::string name = in.text(24);
        std::erase(name, '/');
        std::erase(name, '\0');
        const std::string content = in.text(200);
        if (kind == 4) {
            if (stack.size() > 1) stack.pop_back();
            continue;
        }
        if (name.empty() || name == "." || name == "..") continue;
        const fs::path p = stack.back() / name;
        std::error_code ec;
        // Never through a link made by an earlier record: the harness itself must not write
        // outside the root.
        if (fs::exists(fs::symlink_status(p, ec))) continue;
        switch (kind) {
            case 0:
                if (stack.size() < 6 && fs::create_directory(p, ec)) stack.push_back(p);
                break;
            case 1:
                fuzz::writeAll(p, content);
                break;
            case 2: {
                // Targets: as written, or into the outside directory.
                const std::string target = content.empty() || content[0] != '@'
                                               ? content
                                               : (outside / content.substr(1)).string();
                if (!target.empty() && target.find('\0') == std::string::npos)
                    fs::create_symlink(target, p, ec);
                break;
            }
            case 3:
                ::mkfifo(p.c_str(), 0600);
                break;
        }
    }

    SessionStore store(root);
    for (int round = 0; round < 2; ++round)
        for (const SessionInfo& s : store.scan()) {
            fuzz::requireInside(s.path, root);
            (void)s.capture.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
            if (auto again = store.open(s.path.string()); again.ok())
                fuzz::requireInside(again->path, root);
        }
    store.applyRetention({std::chrono::seconds(0), std::uintmax_t{0}});
    if (snapshot(outside) != before) std::abort();
    return 0;
}
