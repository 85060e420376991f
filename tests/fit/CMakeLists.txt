headbooth_add_gtest(NAME test_fit SOURCES fit_test.cpp rig_test.cpp folds_test.cpp head_region_test.cpp
    LIBS headbooth::pipeline headbooth::synth LABELS integration TIMEOUT 600)
