// Text generated from the field tables: `config dump`, the example file, the key reference.
#include "schema.h"

namespace headbooth::config {
namespace {

using detail::SectionDesc;

/// Walks the schema depth-first, calling fn(section, path, object) for every section.
template <typename Fn>
void walk(const SectionDesc& s, const std::string& path, const void* obj, Fn&& fn) {
    fn(s, path, obj);
    for (const SectionDesc& c : s.children)
        walk(c, path.empty() ? c.key : path + "." + c.key, c.access(const_cast<void*>(obj)), fn);
}

std::string comment(const std::string& text) {
    std::string out = "# ";
    for (char c : text) {
        out += c;
        if (c == '\n') out += "# ";
    }
    return out + "\n";
}

std::string cell(std::string text) {
    std::string out;
    for (char c : text) {
        if (c == '|') out += '\\';
        out += c;
    }
    return out;
}

}  // namespace

std::string dump(const Config& given) {
    // pipeline.detect.background_dir defaults to <storage.state_dir>/background (the loader
    // fills it in); a value equal to that default is dumped as the default "", so that a dump
    // holds what was configured, not what was derived from another key.
    Config config = given;
    if (config.pipeline.detect.backgroundDir == derivedBackgroundDir(config.storage))
        config.pipeline.detect.backgroundDir.clear();
    if (config.pipeline.fit.rigFile == derivedRigFile(config.storage))
        config.pipeline.fit.rigFile.clear();
    std::string out;
    walk(detail::rootSchema(), "", &config,
         [&](const SectionDesc& s, const std::string& path, const void* obj) {
             if (s.fields.empty()) return;
             out += (out.empty() ? "" : "\n") + std::string("[") + path + "]\n";
             for (const auto& f : s.fields) out += f.key + " = " + f.toToml(obj) + "\n";
         });
    return out;
}

std::string exampleFile() {
    const Config defaults;
    std::string out =
        "# headbooth configuration: every key with its default value.\n"
        "#\n"
        "# Installed as /etc/headbooth/headbooth.toml; files in /etc/headbooth/conf.d/*.toml are\n"
        "# applied after it in file-name order, later files overriding earlier ones key by key.\n"
        "# Keep only the keys you change. Check with `headbooth config check`, see the result\n"
        "# with `headbooth config dump`; the reference is docs/config.md.\n"
        "#\n"
        "# Durations take a unit: us, ms, s, min, h, d (\"300ms\", \"1h30min\"). Sizes take a\n"
        "# unit: B, kB, MB, GB, TB, KiB, MiB, GiB, TiB (\"50GiB\").\n"
        "#\n"
        "# Generated from config/src/*.cpp; tests/config fails when this file is out of date.\n";
    walk(detail::rootSchema(), "", &defaults,
         [&](const SectionDesc& s, const std::string& path, const void* obj) {
             if (path.empty()) return;
             if (s.fields.empty()) {
                 out += "\n" + comment("[" + path + "] " + s.doc);
                 return;
             }
             out += "\n" + comment(s.doc);
             out += "[" + path + "]\n";
             for (const auto& f : s.fields) {
                 const std::string constraint = f.constraint();
                 out += comment(f.doc + "\n" + f.type() +
                                (constraint.empty() ? "" : "; " + constraint));
                 out += f.key + " = " + f.toToml(obj) + "\n";
             }
         });
    return out;
}

std::string referenceMarkdown() {
    const Config defaults;
    std::string out;
    walk(detail::rootSchema(), "", &defaults,
         [&](const SectionDesc& s, const std::string& path, const void* obj) {
             if (path.empty()) return;
             out +=
                 (out.empty() ? "" : "\n") + std::string("### `[") + path + "]`\n\n" + s.doc + "\n";
             if (s.fields.empty()) return;
             out += "\n| key | type | default | range / unit | meaning |\n|---|---|---|---|---|\n";
             for (const auto& f : s.fields)
                 out += "| `" + f.key + "` | " + cell(f.type()) + " | `" + cell(f.toToml(obj)) +
                        "` | " + cell(f.constraint()) + " | " + cell(f.doc) + " |\n";
             for (const auto& [key, reason] : s.removed)
                 out +=
                     "\nRemoved: `" + key + "` (" + reason + "); a file that sets it is refused.\n";
         });
    return out;
}

}  // namespace headbooth::config
