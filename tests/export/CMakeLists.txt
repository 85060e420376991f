find_package(assimp REQUIRED)  # the tests re-import Collada/OBJ with Assimp
headbooth_add_gtest(NAME test_export
    SOURCES gltf_test.cpp atomic_file_test.cpp interchange_test.cpp
    LIBS headbooth::pipeline assimp::assimp LABELS unit)
