headbooth_add_gtest(NAME test_synth SOURCES synth_unit_test.cpp
    LIBS headbooth::pipeline LABELS unit)
