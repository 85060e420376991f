headbooth_add_gtest(NAME test_booth SOURCES session_store_test.cpp
    LIBS headbooth::booth LABELS unit)
