headbooth_add_gtest(NAME test_model SOURCES head_template_test.cpp template_cli_test.cpp
    LIBS headbooth::pipeline nlohmann_json::nlohmann_json LABELS unit)
add_dependencies(test_model headbooth)
