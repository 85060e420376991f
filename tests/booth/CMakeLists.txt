headbooth_add_gtest(NAME test_booth SOURCES session_store_test.cpp event_loop_test.cpp control_socket_test.cpp batch_test.cpp
    LIBS headbooth::booth LABELS unit)
