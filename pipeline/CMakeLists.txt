# The pipeline folder builds three libraries. Sources are globbed per stage folder:
# pipeline/src/<stage>/*.cpp with headers in pipeline/include/headbooth/pipeline/<stage>/.
#
# headbooth::pipeline_core — pipeline/src/core: images, meshes, head models, views, the CPU
# rasterizer and shading (Eigen, OpenCV, JSON). Capture and display link only this.
file(GLOB_RECURSE HEADBOOTH_PIPELINE_CORE_SOURCES CONFIGURE_DEPENDS
    ${CMAKE_CURRENT_SOURCE_DIR}/src/core/*.cpp)
add_library(headbooth_pipeline_core ${HEADBOOTH_PIPELINE_CORE_SOURCES})
add_library(headbooth::pipeline_core ALIAS headbooth_pipeline_core)
target_include_directories(headbooth_pipeline_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(JPEG REQUIRED)  # libjpeg-turbo: the JPEG integrity check; 4:4:4 normal maps (export)
target_link_libraries(headbooth_pipeline_core
    PUBLIC headbooth::config Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads
    PRIVATE JPEG::JPEG)

# headbooth::pipeline — the stages (model, detect, register, fit, texture, export, pipeline):
# pure image/geometry code (no cameras, GPIO, display or daemon).
file(GLOB_RECURSE HEADBOOTH_PIPELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER HEADBOOTH_PIPELINE_SOURCES EXCLUDE REGEX "/src/(core|synth)/")
add_library(headbooth_pipeline ${HEADBOOTH_PIPELINE_SOURCES})
add_library(headbooth::pipeline ALIAS headbooth_pipeline)
target_include_directories(headbooth_pipeline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(headbooth_pipeline
    PUBLIC headbooth::pipeline_core headbooth::config Eigen3::Eigen ${OpenCV_LIBS}
        nlohmann_json::nlohmann_json Threads::Threads
    PRIVATE PkgConfig::DLIB
    # dlib's .pc names BLAS/LAPACK by full path, which CMake turns into link options placed
    # before the objects; list them as libraries so they follow the static archive.
    lapack blas)
target_compile_definitions(headbooth_pipeline PRIVATE
    HEADBOOTH_DLIB_MODEL="${HEADBOOTH_DLIB_MODEL}" HEADBOOTH_HAAR_DIR="${HEADBOOTH_HAAR_DIR}")
# export (pipeline/src/export): glTF via Debian's shared tinygltf, Collada/OBJ via Assimp.
find_package(TinyGLTF REQUIRED)
find_package(assimp REQUIRED)
target_link_libraries(headbooth_pipeline PRIVATE TinyGLTF::TinyGLTF assimp::assimp JPEG::JPEG)

# headbooth::synth — pipeline/src/synth: the synthetic-person generator (ground-truth fixtures,
# calibration targets). Used by the CLI (`headbooth fixtures`, `eval`), the tests and the
# benchmarks; the production pipeline and the daemon do not link it.
file(GLOB_RECURSE HEADBOOTH_SYNTH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/synth/*.cpp)
add_library(headbooth_synth ${HEADBOOTH_SYNTH_SOURCES})
add_library(headbooth::synth ALIAS headbooth_synth)
target_link_libraries(headbooth_synth PUBLIC headbooth::pipeline)
