# Display tests (label render): headless EGL on Mesa llvmpipe, pixels compared with analytic
# shapes, the CPU rasterizer and goldens in golden/ (regenerate: HEADBOOTH_UPDATE_GOLDENS=1, see
# docs/display.md). The kms test skips when no DRM device exists.
headbooth_add_gtest(NAME test_display
    SOURCES display_test.cpp screens_test.cpp head_test.cpp framing_test.cpp
    LIBS headbooth::display headbooth::pipeline headbooth::synth headbooth::config
    LABELS render)
target_include_directories(test_display PRIVATE ${CMAKE_SOURCE_DIR}/display/src)
target_link_libraries(test_display PRIVATE PkgConfig::HB_GLES)
