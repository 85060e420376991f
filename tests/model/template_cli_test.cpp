// `headbooth template export` end to end: the files it writes, read back by loadTemplate and
// checked by the Khronos glTF-Validator (tools/gltf-validate.mjs, installed by install-deps).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "headbooth/pipeline/model/head_template.h"
#include "headbooth_test/paths.h"

namespace fs = std::filesystem;
using namespace headbooth::pipeline;

namespace {

struct RunResult {
    int status = -1;
    std::string out;
};

RunResult run(const std::string& cmd) {
    RunResult r;
    FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
    if (!p) return r;
    std::array<char, 4096> buf{};
    std::size_t n;
    while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int st = ::pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

}  // namespace

TEST(TemplateCli, ExportWritesAValidGlbAndCompleteJson) {
    const std::string cli = headbooth::test::cliPath();
    const std::string src = headbooth::test::sourceDir().string();
    ASSERT_TRUE(fs::exists(cli)) << cli;
    const fs::path dir =
        fs::temp_directory_path() / ("headbooth_template_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    const RunResult r = run("'" + cli + "' template export --out '" + dir.string() + "'");
    ASSERT_EQ(r.status, 0) << r.out;
    ASSERT_TRUE(fs::exists(dir / "template.glb"));
    ASSERT_TRUE(fs::exists(dir / "template.json"));

    nlohmann::json j;
    std::ifstream(dir / "template.json") >> j;
    EXPECT_EQ(j["format"], "headbooth-template/1");
    EXPECT_GE(j["triangle_count"].get<int>(), 30000);
    EXPECT_EQ(j["landmarks"]["front"].size(), 68u);
    for (const auto& name : model::profileLandmarkNames())
        EXPECT_TRUE(j["landmarks"]["profile"].contains(name)) << name;

    auto t = model::loadTemplate((dir / "template.glb").string(), (dir / "template.json").string());
    ASSERT_TRUE(t.ok()) << t.error().message;
    EXPECT_GE(t->mesh.triangleCount(), 30000u);

    const std::string validator = src + "/tools/gltf-validate.mjs";
    ASSERT_TRUE(fs::exists(src + "/tools/node_modules/gltf-validator"))
        << "run scripts/install-deps to install the Khronos glTF-Validator";
    const RunResult v = run("node '" + validator + "' '" + (dir / "template.glb").string() + "'");
    EXPECT_EQ(v.status, 0) << v.out;
    const auto report = nlohmann::json::parse(v.out, nullptr, false);
    ASSERT_FALSE(report.is_discarded()) << v.out;
    EXPECT_EQ(report["issues"]["numErrors"], 0);

    // A missing output location is a usage error.
    const RunResult bad = run("'" + cli + "' template export --out /proc/headbooth-no-such-dir");
    EXPECT_NE(bad.status, 0);
    fs::remove_all(dir);
}
