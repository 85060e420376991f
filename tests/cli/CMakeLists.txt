headbooth_add_gtest(NAME test_cli
    SOURCES cli_test.cpp
    LIBS headbooth::config
    LABELS integration)
add_dependencies(test_cli headbooth)
