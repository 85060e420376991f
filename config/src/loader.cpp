// Reading, merging and validating config files. The only file that includes toml++.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <map>
#include <sstream>
#include <system_error>

#include <toml++/toml.h>

#include "headbooth/utf8.h"
#include "schema.h"

namespace headbooth::config {
namespace fs = std::filesystem;

std::string ConfigIssue::format() const {
    std::string out = file.empty() ? std::string("(defaults)") : file;
    if (line > 0) out += ":" + std::to_string(line);
    out += ": ";
    if (!key.empty()) out += key + ": ";
    return out + message;
}

namespace {

std::string joinIssues(const std::vector<ConfigIssue>& issues) {
    std::string out;
    for (const ConfigIssue& i : issues) out += (out.empty() ? "" : "\n") + i.format();
    return out;
}

constexpr std::uintmax_t kMaxFileBytes = 1 << 20;

// The schema is four levels deep. toml++ parses dotted keys, tables and arrays recursively, so
// input nested thousands deep would exhaust the stack: refuse it before the parser sees it.
constexpr int kMaxNesting = 32;

/// Line where `text` nests deeper than kMaxNesting (brackets and braces open, plus the dots of
/// the key or value being read), or 0. A lexical scan: strings and comments are skipped.
int tooDeepLine(std::string_view text) {
    int line = 1, depth = 0, dots = 0;
    const std::size_t n = text.size();
    for (std::size_t i = 0; i < n; ++i) {
        const char c = text[i];
        if (c == '\n') {
            ++line;
            dots = 0;
        } else if (c == '#') {
            while (i + 1 < n && text[i + 1] != '\n') ++i;
        } else if (c == '"' || c == '\'') {
            const bool multi = text.substr(i, 3) == std::string(3, c);
            std::size_t j = i + (multi ? 3 : 1);
            for (; j < n; ++j) {
                if (c == '"' && text[j] == '\\') {
                    if (j + 1 < n && text[j + 1] == '\n') ++line;
                    ++j;
                } else if (text[j] == '\n') {
                    ++line;
                    if (!multi) break;
                } else if (text[j] == c && (!multi || text.substr(j, 3) == std::string(3, c))) {
                    if (multi) j += 2;
                    break;
                }
            }
            i = j;
        } else if (c == '[' || c == '{') {
            if (++depth + dots > kMaxNesting) return line;
        } else if (c == ']' || c == '}') {
            if (depth > 0) --depth;
            dots = 0;
        } else if (c == '.') {
            if (depth + ++dots > kMaxNesting) return line;
        } else if (c == '=' || c == ',') {
            dots = 0;
        }
    }
    return 0;
}

struct Where {
    int fileIndex = 0;
    std::string file;
    int line = 0;
    std::string value;  // TOML text, for override notes
    long sequence = 0;
};

struct LoadState {
    Config config;
    std::vector<std::pair<int, ConfigIssue>> issues;  // (file index, issue)
    std::map<std::string, Where> where;               // dotted key -> last place it was set
    std::vector<std::string> overrides;
    long sequence = 0;

    void error(int fileIndex, std::string file, int line, std::string key, std::string message) {
        issues.push_back(
            {fileIndex, ConfigIssue{std::move(file), line, std::move(key), std::move(message)}});
    }
};

detail::Value toValue(const toml::node& node) {
    detail::Value v;
    v.line = static_cast<int>(node.source().begin.line);
    using K = detail::Value::Kind;
    switch (node.type()) {
        case toml::node_type::string:
            v.kind = K::String;
            v.text = node.as_string()->get();
            break;
        case toml::node_type::integer:
            v.kind = K::Integer;
            v.integer = node.as_integer()->get();
            break;
        case toml::node_type::floating_point:
            v.kind = K::Float;
            v.real = node.as_floating_point()->get();
            break;
        case toml::node_type::boolean:
            v.kind = K::Boolean;
            v.boolean = node.as_boolean()->get();
            break;
        case toml::node_type::array:
            v.kind = K::Array;
            for (const toml::node& item : *node.as_array()) v.items.push_back(toValue(item));
            break;
        case toml::node_type::table:
            v.kind = K::Table;
            break;
        default:
            v.kind = K::DateTime;
            break;
    }
    return v;
}

/// Dotted paths of every key and section named `leaf`, for "did you mean rig.flash_pulse?"
/// when a key sits in the wrong section.
void findLeaf(const detail::SectionDesc& s, const std::string& prefix, const std::string& leaf,
              std::vector<std::string>& out) {
    for (const auto& f : s.fields)
        if (f.key == leaf) out.push_back(prefix + f.key);
    for (const auto& c : s.children) {
        if (c.key == leaf) out.push_back(prefix + c.key);
        findLeaf(c, prefix + c.key + ".", leaf, out);
    }
}

std::string unknownKeyMessage(const detail::SectionDesc& section, const std::string& key,
                              bool isTable) {
    std::string msg = isTable ? "unknown section" : "unknown key";
    std::vector<std::string> candidates;
    for (const auto& f : section.fields) candidates.push_back(f.key);
    for (const auto& c : section.children) candidates.push_back(c.key);
    if (auto near = detail::closest(key, candidates))
        return msg + " (did you mean \"" + *near + "\"?)";
    std::vector<std::string> elsewhere;
    findLeaf(detail::rootSchema(), "", key, elsewhere);
    if (!elsewhere.empty()) return msg + " here (did you mean " + elsewhere.front() + "?)";
    return msg;
}

/// A key as written in a dotted path: bare if it may be bare in TOML, else quoted (so that a
/// key with control characters cannot break the one-line-per-error output).
std::string displayKey(const std::string& key) {
    const bool bare = !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '-';
    });
    return bare ? key : detail::quote(key);
}

int keyLine(const toml::key& k, const toml::node& node) {
    if (k.source().begin.line > 0) return static_cast<int>(k.source().begin.line);
    return static_cast<int>(node.source().begin.line);
}

void applyTable(const detail::SectionDesc& section, void* obj, const toml::table& table,
                const std::string& prefix, int fileIndex, const std::string& file, LoadState& st) {
    for (auto&& [k, node] : table) {
        const std::string key(k.str());
        const std::string full = prefix.empty() ? displayKey(key) : prefix + "." + displayKey(key);
        const int line = keyLine(k, node);
        if (const detail::FieldDesc* f = section.field(key)) {
            if (node.is_table()) {
                st.error(fileIndex, file, line, full,
                         "expected " + f->type() + ", got a table (this is a key, not a section)");
                continue;
            }
            const detail::Value v = toValue(node);
            std::string error;
            if (!f->parse(obj, v, error)) {
                st.error(fileIndex, file, line, full, error);
                continue;
            }
            std::string text = f->toToml(obj);
            auto it = st.where.find(full);
            if (it != st.where.end() && it->second.fileIndex != fileIndex &&
                it->second.value != text)
                st.overrides.push_back(file + ":" + std::to_string(line) + ": " + full + " = " +
                                       text + " overrides " + it->second.file + ":" +
                                       std::to_string(it->second.line) + " (" + it->second.value +
                                       ")");
            st.where[full] = Where{fileIndex, file, line, std::move(text), ++st.sequence};
        } else if (const detail::SectionDesc* child = section.child(key)) {
            if (!node.is_table()) {
                st.error(fileIndex, file, line, full,
                         "expected a section [" + full + "], got " +
                             detail::describeValue(toValue(node)));
                continue;
            }
            applyTable(*child, child->access(obj), *node.as_table(), full, fileIndex, file, st);
        } else if (const std::string* reason = section.removedReason(key)) {
            st.error(fileIndex, file, line, full, "removed key (" + *reason + "); delete it");
        } else {
            st.error(fileIndex, file, line, full, unknownKeyMessage(section, key, node.is_table()));
        }
    }
}

void applyDocument(std::string_view text, const std::string& file, int fileIndex, LoadState& st) {
    if (const std::size_t bad = firstInvalidUtf8(text); bad != std::string_view::npos) {
        const int line =
            1 + static_cast<int>(std::count(text.begin(), text.begin() + bad, '\n'));
        char hex[8];
        std::snprintf(hex, sizeof hex, "0x%02x", static_cast<unsigned char>(text[bad]));
        st.error(fileIndex, file, line, "",
                 std::string("not valid UTF-8 (byte ") + hex + "); config files must be UTF-8");
        return;
    }
    if (const int line = tooDeepLine(text); line > 0) {
        st.error(fileIndex, file, line, "",
                 "nested deeper than " + std::to_string(kMaxNesting) +
                     " levels (dotted keys, tables, arrays); not a config file");
        return;
    }
    toml::table table;
    try {
        table = toml::parse(text, std::string_view(file));
    } catch (const toml::parse_error& e) {
        st.error(fileIndex, file, static_cast<int>(e.source().begin.line), "",
                 "TOML syntax error: " + std::string(e.description()));
        return;
    }
    applyTable(detail::rootSchema(), &st.config, table, "", fileIndex, file, st);
}

void runValidators(const detail::SectionDesc& section, const void* obj, const std::string& prefix,
                   LoadState& st) {
    for (const auto& validate : section.validators) {
        detail::Checker checker;
        validate(obj, checker);
        for (auto& [key, message] : checker.problems) {
            const std::string full = prefix + "." + key;
            // Point at the key if a file set it, else at the last key of the section set.
            const Where* at = nullptr;
            if (auto it = st.where.find(full); it != st.where.end()) {
                at = &it->second;
            } else {
                for (const auto& [k, w] : st.where)
                    if (k.rfind(prefix + ".", 0) == 0 &&
                        (at == nullptr || w.sequence > at->sequence))
                        at = &w;
            }
            if (at != nullptr)
                st.error(at->fileIndex, at->file, at->line, full, message);
            else
                st.error(1 << 30, "", 0, full, message);
        }
    }
    for (const auto& child : section.children)
        runValidators(child, child.access(const_cast<void*>(obj)),
                      prefix.empty() ? child.key : prefix + "." + child.key, st);
}

Loaded finish(LoadState& st, std::vector<fs::path> files) {
    runValidators(detail::rootSchema(), &st.config, "", st);
    // Keys whose default lies under another key's directory.
    if (auto& bg = st.config.pipeline.detect.backgroundDir; bg.empty())
        bg = derivedBackgroundDir(st.config.storage);
    if (auto& rig = st.config.pipeline.fit.rigFile; rig.empty())
        rig = derivedRigFile(st.config.storage);
    if (!st.issues.empty()) {
        std::stable_sort(st.issues.begin(), st.issues.end(), [](const auto& a, const auto& b) {
            return a.first != b.first ? a.first < b.first : a.second.line < b.second.line;
        });
        std::vector<ConfigIssue> issues;
        for (auto& [index, issue] : st.issues) issues.push_back(std::move(issue));
        throw ConfigError(std::move(issues));
    }
    return Loaded{std::move(st.config), std::move(files), std::move(st.overrides)};
}

/// Reads a config file into `text` (at most kMaxFileBytes + 1 bytes); "" or why not. Only
/// regular files: a FIFO or device would block start-up and reload, so the file is opened
/// without blocking and checked before anything is read.
std::string readConfigFile(const fs::path& path, std::string& text) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) return std::string("cannot read: ") + std::strerror(errno);
    struct stat st {};
    std::string problem;
    if (::fstat(fd, &st) != 0)
        problem = std::string("cannot read: ") + std::strerror(errno);
    else if (S_ISDIR(st.st_mode))
        problem = "is a directory, not a config file";
    else if (!S_ISREG(st.st_mode))
        problem = "not a regular file (a FIFO, socket or device); not read";
    char buf[8192];
    while (problem.empty() && text.size() <= kMaxFileBytes) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) problem = std::string("cannot read: ") + std::strerror(errno);
        if (n <= 0) break;
        text.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fd);
    return problem;
}

}  // namespace

ConfigError::ConfigError(std::vector<ConfigIssue> issues)
    : std::runtime_error(joinIssues(issues)), issues_(std::move(issues)) {}

std::vector<fs::path> configFiles(const fs::path& location) {
    std::error_code ec;
    fs::path dir = location.empty() ? fs::path(kDefaultConfigDir) : location;
    if (!location.empty() && !fs::is_directory(location, ec)) return {location};
    std::vector<fs::path> files;
    // Present as a name (even a dangling or looping link) = read, so that reading reports it.
    if (fs::exists(fs::symlink_status(dir / "headbooth.toml", ec)))
        files.push_back(dir / "headbooth.toml");
    const fs::path confd = dir / "conf.d";
    // A conf.d that exists but cannot be resolved (a symlink loop, a dangling link, no
    // permission) is an error, not "no drop-ins": the operator's overrides would be ignored.
    const fs::file_status confdType = fs::status(confd, ec);
    if (ec && fs::symlink_status(confd).type() != fs::file_type::not_found)
        throw ConfigError({ConfigIssue{confd.string(), 0, "", "cannot open: " + ec.message()}});
    if (!fs::is_directory(confdType)) return files;
    std::vector<fs::path> extra;
    fs::directory_iterator it(confd, ec);
    for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        if (name.empty() || name[0] == '.' || it->path().extension() != ".toml") continue;
        extra.push_back(it->path());
    }
    if (ec) throw ConfigError({ConfigIssue{confd.string(), 0, "", "cannot list: " + ec.message()}});
    std::sort(extra.begin(), extra.end(), [](const fs::path& a, const fs::path& b) {
        return a.filename().string() < b.filename().string();
    });
    files.insert(files.end(), extra.begin(), extra.end());
    return files;
}

Loaded loadFiles(const std::vector<fs::path>& files) {
    LoadState st;
    for (std::size_t i = 0; i < files.size(); ++i) {
        const std::string name = files[i].string();
        const int index = static_cast<int>(i);
        std::string text;
        if (std::string problem = readConfigFile(files[i], text); !problem.empty()) {
            st.error(index, name, 0, "", problem);
            continue;
        }
        if (text.size() > kMaxFileBytes) {
            st.error(index, name, 0, "", "larger than 1 MiB; not a config file");
            continue;
        }
        applyDocument(text, name, index, st);
    }
    return finish(st, files);
}

Loaded load(const fs::path& location) {
    return loadFiles(configFiles(location));
}

Loaded loadString(std::string_view toml, std::string_view name) {
    LoadState st;
    applyDocument(toml, std::string(name), 0, st);
    return finish(st, {});
}

}  // namespace headbooth::config
