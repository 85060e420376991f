// docs/config.md and config/examples/headbooth.toml are generated from the field tables; these
// tests fail when either drifts. HEADBOOTH_UPDATE_DOCS=1 rewrites both files instead.
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "headbooth/config/config.h"
#include "headbooth_test/paths.h"

namespace headbooth::config {
namespace {

const std::string kSource = headbooth::test::sourceDir().string();
const std::string kBegin = "<!-- BEGIN GENERATED KEYS (tests/config/docs_test.cpp) -->\n";
const std::string kEnd = "<!-- END GENERATED KEYS -->\n";

std::string readFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

bool updating() {
    const char* v = std::getenv("HEADBOOTH_UPDATE_DOCS");
    return v != nullptr && std::string(v) == "1";
}

TEST(ConfigDocs, ExampleFileMatchesTheFieldTables) {
    const std::string path = kSource + "/config/examples/headbooth.toml";
    if (updating()) std::ofstream(path, std::ios::binary) << exampleFile();
    EXPECT_EQ(readFile(path), exampleFile())
        << path
        << " is out of date; regenerate with HEADBOOTH_UPDATE_DOCS=1 build/tests/test_config";
}

TEST(ConfigDocs, ExampleFileLoadsToTheDefaults) {
    const Loaded l = load(kSource + "/config/examples/headbooth.toml");
    EXPECT_EQ(dump(l.config), dump(Config{}));
}

TEST(ConfigDocs, ReferenceMatchesTheFieldTables) {
    const std::string path = kSource + "/docs/config.md";
    std::string text = readFile(path);
    const auto begin = text.find(kBegin);
    const auto end = text.find(kEnd);
    ASSERT_NE(begin, std::string::npos) << path << " lacks the line " << kBegin;
    ASSERT_NE(end, std::string::npos) << path << " lacks the line " << kEnd;
    const std::string current = text.substr(begin + kBegin.size(), end - begin - kBegin.size());
    const std::string expected = "\n" + referenceMarkdown() + "\n";
    if (updating() && current != expected) {
        text.replace(begin + kBegin.size(), end - begin - kBegin.size(), expected);
        std::ofstream(path, std::ios::binary) << text;
        return;
    }
    EXPECT_EQ(current, expected)
        << path
        << " is out of date; regenerate with HEADBOOTH_UPDATE_DOCS=1 build/tests/test_config";
}

}  // namespace
}  // namespace headbooth::config
