headbooth_add_gtest(NAME test_export
    SOURCES gltf_test.cpp atomic_file_test.cpp
    LIBS headbooth::pipeline LABELS unit)
