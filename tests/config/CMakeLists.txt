headbooth_add_gtest(NAME test_config
    SOURCES units_test.cpp loader_test.cpp docs_test.cpp log_test.cpp visitor_text_test.cpp
    LIBS headbooth::config
    LABELS unit)
