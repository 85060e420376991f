find_package(assimp REQUIRED)  # the integration tests re-import Collada/OBJ with Assimp
# Fast, self-contained: writer/reader round trips, conventions, atomic writes, bad input.
headbooth_add_gtest(NAME test_export
    SOURCES gltf_test.cpp atomic_file_test.cpp
    LIBS headbooth::pipeline LABELS unit)
# With the tools people use: Khronos glTF-Validator (node), xmllint, Assimp re-import, renders.
headbooth_add_gtest(NAME test_export_integration
    SOURCES validator_test.cpp interchange_test.cpp render_test.cpp
    LIBS headbooth::pipeline assimp::assimp LABELS integration)
