headbooth_add_gtest(NAME test_model SOURCES head_template_test.cpp
    LIBS headbooth::pipeline LABELS unit)
