# Batch integration tests: the runner over synthetic sessions and its HTML gallery
# checked in a real browser (Debian's chromium, headless; skipped when it is not installed), and
# `headbooth batch` through the CLI binary (skipped when the binary has no batch command).
headbooth_add_gtest(NAME test_batch SOURCES batch_gallery_test.cpp batch_yield_test.cpp batch_cli_test.cpp batch_hostile_test.cpp
    LIBS headbooth::booth LABELS integration batch TIMEOUT 180)
add_dependencies(test_batch headbooth)

# The CLI with the real pipeline on sessions made from `headbooth fixtures synth` (selection,
# reruns, kills, concurrent runners and SIGTERM): four tests of about 40 s, 90 s, 8 s and 20 s on a
# loaded 2-core machine (texture size 256, see the source); the first run on a clean tree also
# renders two fixtures into build/tests/batch/fixtures. Beside four other builds the first two take
# 220 s and more than 240 s, so the timeout is a hang guard with room, not a speed check.
headbooth_add_gtest(NAME test_batch_pipeline SOURCES batch_pipeline_test.cpp batch_interrupt_test.cpp
    LIBS headbooth::booth LABELS integration batch e2e TIMEOUT 600)
add_dependencies(test_batch_pipeline headbooth)
