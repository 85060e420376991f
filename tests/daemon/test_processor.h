#pragma once
// A cheap SessionProcessor for the daemon tests (the real pipeline is far too slow for dozens of
// captures on a loaded 2-core machine). It does real work on the stored capture: decodes
// front.png and profile.png (failing like the pipeline would on unreadable input), builds a
// small textured sphere from the front image, writes head.glb with the export module and
// report.json last. Environment knobs:
//   HEADBOOTH_TEST_PROCESS_MS      extra time spent in 20 ms cancellable steps (kill -9 windows)
//   HEADBOOTH_TEST_FAIL_EVERY=N    every N-th session fails with FitFailed (error paths)

#include "headbooth/booth/batch.h"

namespace headbooth::booth::test {

class TestSessionProcessor final : public SessionProcessor {
  public:
    Result<void> process(const SessionInfo& session, const fs::path& outputDir,
                         const CancelToken& cancel) override;

  private:
    int count_ = 0;
};

inline constexpr const char* kTestPipelineVersion = "test-processor/1";

}  // namespace headbooth::booth::test
