add_test(NAME systemd.verify_batch_units
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify-units.sh ${CMAKE_BINARY_DIR}
                 headbooth-batch.service headbooth-batch.timer)
set_tests_properties(systemd.verify_batch_units PROPERTIES LABELS "integration;batch" SKIP_RETURN_CODE 77)
if(EXISTS ${CMAKE_SOURCE_DIR}/apps/headboothd/CMakeLists.txt)
    add_test(NAME systemd.verify_daemon_unit
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify-units.sh ${CMAKE_BINARY_DIR}
                     headbooth.service)
    set_tests_properties(systemd.verify_daemon_unit PROPERTIES LABELS "integration;e2e"
                         SKIP_RETURN_CODE 77)
endif()
# Exposure scores of both services (printed; each must be below 4).
if(EXISTS ${CMAKE_SOURCE_DIR}/apps/headboothd/CMakeLists.txt)
    add_test(NAME systemd.security_score
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify-units.sh --security-below 4
                     ${CMAKE_BINARY_DIR} headbooth.service headbooth-batch.service)
    set_tests_properties(systemd.security_score PROPERTIES LABELS "integration" SKIP_RETURN_CODE 77)
endif()
