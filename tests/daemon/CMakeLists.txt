# Daemon tests. headboothd_test is runDaemon() with the cheap test processor
# (test_processor.h); the e2e tests start it as a separate process.
add_executable(headboothd_test headboothd_test_main.cpp test_processor.cpp)
target_link_libraries(headboothd_test PRIVATE headbooth::booth)
set_target_properties(headboothd_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)

headbooth_add_gtest(NAME test_daemon SOURCES daemon_test.cpp daemon_recovery_test.cpp
    daemon_control_test.cpp instance_test.cpp visitor_screens_test.cpp
    default_settings_test.cpp
    LIBS headbooth::booth LABELS e2e integration TIMEOUT 300)
add_dependencies(test_daemon headboothd_test headbooth)
if(TARGET headboothd)
    add_dependencies(test_daemon headboothd)
endif()
