headbooth_add_gtest(NAME test_synth SOURCES synth_unit_test.cpp
    LIBS headbooth::synth LABELS unit)
headbooth_add_gtest(NAME test_synth_fixture SOURCES synth_fixture_test.cpp
    LIBS headbooth::synth LABELS integration)
add_dependencies(test_synth_fixture headbooth)
headbooth_add_gtest(NAME test_synth_dlib SOURCES synth_dlib_test.cpp
    LIBS headbooth::synth PkgConfig::DLIB ${DLIB_LDFLAGS_OTHER} LABELS integration TIMEOUT 600)
target_compile_definitions(test_synth_dlib PRIVATE HEADBOOTH_DLIB_MODEL="${HEADBOOTH_DLIB_MODEL}")
