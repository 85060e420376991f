# headbooth::pipeline — pure image/geometry code (no cameras, GPIO, display or daemon).
# Sources are globbed per stage folder: pipeline/src/<stage>/*.cpp with headers in
# pipeline/include/headbooth/pipeline/<stage>/.
file(GLOB_RECURSE HEADBOOTH_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(headbooth_pipeline ${HEADBOOTH_PIPELINE_SOURCES})
add_library(headbooth::pipeline ALIAS headbooth_pipeline)
target_include_directories(headbooth_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(headbooth_pipeline
    PUBLIC headbooth::config Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads
    PRIVATE PkgConfig::DLIB
    # dlib's .pc names BLAS/LAPACK by full path, which CMake turns into link options placed
    # before the objects; list them as libraries so they follow the static archive.
    lapack blas)
target_compile_definitions(headbooth_pipeline PRIVATE
    HEADBOOTH_DLIB_MODEL="${HEADBOOTH_DLIB_MODEL}" HEADBOOTH_HAAR_DIR="${HEADBOOTH_HAAR_DIR}")
# export (pipeline/src/export): glTF via Debian's shared tinygltf, Collada/OBJ via Assimp.
find_package(TinyGLTF REQUIRED)
find_package(assimp REQUIRED)
find_package(JPEG REQUIRED)  # libjpeg-turbo, for 4:4:4 normal maps
target_link_libraries(headbooth_pipeline PRIVATE TinyGLTF::TinyGLTF assimp::assimp JPEG::JPEG)
