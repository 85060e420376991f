# Capture tests: CTest labels "capture" + "unit" (devices faked) or "integration" (rig end to end,
# CLI). Tests that need real hardware skip (GTEST_SKIP) when it is absent.
headbooth_add_gtest(NAME test_capture
    SOURCES v4l2_test.cpp gpio_test.cpp libcamera_test.cpp fixture_rig_test.cpp
    LIBS headbooth::capture LABELS capture unit)
headbooth_add_gtest(NAME test_capture_cli SOURCES cli_test.cpp
    LIBS headbooth::capture LABELS capture integration)
add_dependencies(test_capture_cli headbooth)
