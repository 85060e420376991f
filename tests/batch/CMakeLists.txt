# Batch integration tests (issue 12): the runner over synthetic sessions and its HTML gallery
# checked in a real browser (Debian's chromium, headless; skipped when it is not installed), and
# `headbooth batch` through the CLI binary (skipped when the binary has no batch command).
headbooth_add_gtest(NAME test_batch SOURCES batch_gallery_test.cpp batch_yield_test.cpp batch_cli_test.cpp
    LIBS headbooth::booth LABELS integration batch TIMEOUT 180)
