# headbooth_add_gtest(NAME name SOURCES ... LIBS ... LABELS ... [TIMEOUT s])
# Builds one GoogleTest binary and registers its tests with CTest (gtest_discover_tests).
# Tests get HEADBOOTH_SOURCE_DIR / HEADBOOTH_BINARY_DIR / HEADBOOTH_CLI in their environment
# (headbooth_test/paths.h reads them, with fall-backs for a test binary run by hand).
function(headbooth_add_gtest)
    cmake_parse_arguments(T "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
    if(NOT T_TIMEOUT)
        set(T_TIMEOUT 300)
    endif()
    add_executable(${T_NAME} ${T_SOURCES})
    target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main GTest::gmock)
    # No absolute paths on the compile line (tests/support/headbooth_test/paths.h finds the trees
    # at run time), so the compiler cache serves every clone of the project.
    target_include_directories(${T_NAME} PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
    set_target_properties(${T_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    gtest_discover_tests(${T_NAME}
        PROPERTIES TIMEOUT ${T_TIMEOUT}
        DISCOVERY_TIMEOUT 60)
    # ENVIRONMENT and LABELS are lists, and gtest_discover_tests splits list-valued PROPERTIES
    # into separate arguments (only the first entry would survive). Set them from a CTest include
    # file that runs after the discovered tests are defined, each list in one quoted argument.
    set(_env_file ${CMAKE_CURRENT_BINARY_DIR}/${T_NAME}_environment.cmake)
    file(WRITE ${_env_file}
        "foreach(_t IN LISTS ${T_NAME}_TESTS)\n"
        "  set_tests_properties(\"\${_t}\" PROPERTIES LABELS \"${T_LABELS}\" ENVIRONMENT \"HEADBOOTH_SOURCE_DIR=${CMAKE_SOURCE_DIR};HEADBOOTH_BINARY_DIR=${CMAKE_BINARY_DIR};HEADBOOTH_CLI=${CMAKE_BINARY_DIR}/bin/headbooth\")\n"
        "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${_env_file})
endfunction()
