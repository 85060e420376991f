# `headbooth gallery` on small synthetic pairs, and the overlays `detect` and `process` write when
# detection fails (CLI end to end).
headbooth_add_gtest(NAME test_gallery SOURCES gallery_test.cpp failure_overlay_test.cpp
    LIBS headbooth::pipeline LABELS integration TIMEOUT 600)
add_dependencies(test_gallery headbooth)
