#pragma once
// What the daemon tests check in a session store after a run (gtest assertions).

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "headbooth/booth/session_store.h"
#include "headbooth/pipeline/core/image.h"
#include "headbooth/pipeline/export/gltf.h"
#include "test_processor.h"

namespace headbooth::booth::test {

namespace fs = std::filesystem;

/// Every stored session: raw pair readable; "processed" only with a readable head.glb.
inline void checkStore(const fs::path& root, int* captured = nullptr, int* processed = nullptr,
                       const std::string& pipelineVersion = kTestPipelineVersion) {
    SessionStore store(root);
    int c = 0, p = 0;
    for (const SessionInfo& s : store.scan()) {
        SCOPED_TRACE(s.id);
        ASSERT_NE(s.state, SessionState::Incomplete) << s.problem;
        ++c;
        for (const char* f :
             {"front.png", "profile.png", "front_ambient.png", "profile_ambient.png"}) {
            auto img = pipeline::core::readImage((s.path / f).string());
            ASSERT_TRUE(img) << f << ": " << img.error().message;
            EXPECT_GT(img->width, 0);
        }
        EXPECT_EQ(s.capture.value("format", ""), "headbooth-capture/1");
        if (s.state == SessionState::Processed) {
            ++p;
            auto m = pipeline::exporter::readGlb((s.path / "output" / "head.glb").string());
            ASSERT_TRUE(m) << m.error().message;
            EXPECT_GT(m->mesh.triangleCount(), 0u);
            EXPECT_EQ(s.report.value("pipeline_version", ""), pipelineVersion);
            EXPECT_FALSE(s.report.value("config_hash", "").empty());
        }
        // No half-published outputs under the final name.
        std::error_code ec;
        if (fs::exists(s.path / "output", ec)) {
            EXPECT_TRUE(fs::exists(s.path / "output" / "report.json"));
        }
    }
    if (captured) *captured = c;
    if (processed) *processed = p;
}

}  // namespace headbooth::booth::test
