headbooth_add_gtest(NAME test_texture
    SOURCES compensation_test.cpp robust_boundary_test.cpp steps_test.cpp mapping_test.cpp
    LIBS headbooth::pipeline LABELS unit)
headbooth_add_gtest(NAME test_texture_stage
    SOURCES stage_test.cpp synth_test.cpp
    LIBS headbooth::pipeline headbooth::synth LABELS integration)
