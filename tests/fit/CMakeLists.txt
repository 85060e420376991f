headbooth_add_gtest(NAME test_fit SOURCES fit_test.cpp rig_test.cpp LIBS headbooth::pipeline LABELS integration TIMEOUT 600)
