headbooth_add_gtest(NAME test_texture
    SOURCES compensation_test.cpp robust_boundary_test.cpp steps_test.cpp mapping_test.cpp
    LIBS headbooth::pipeline LABELS unit)
headbooth_add_gtest(NAME test_texture_stage
    SOURCES stage_test.cpp synth_test.cpp
    LIBS headbooth::pipeline headbooth::synth LABELS integration)
# The texture of the real development pairs against the reference masks (HEADBOOTH_REALPAIRS;
# skipped without them).
headbooth_add_gtest(NAME test_texture_realpairs SOURCES realpairs_texture_test.cpp
    LIBS headbooth::pipeline LABELS integration TIMEOUT 900)
