# Every external dependency is found here, once, so module CMakeLists only link targets.
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs objdetect calib3d photo stitching)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG QUIET)
if(NOT TARGET CLI11::CLI11)
    add_library(CLI11::CLI11 INTERFACE IMPORTED)
endif()
find_package(spdlog REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(DLIB REQUIRED IMPORTED_TARGET dlib-1)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
if(HEADBOOTH_BUILD_TESTS)
    find_package(GTest REQUIRED)
endif()
if(HEADBOOTH_BUILD_BENCH)
    find_package(benchmark REQUIRED)
endif()

# Debian data files the pipeline loads at run time.
set(HEADBOOTH_DLIB_MODEL "/usr/share/dlib/shape_predictor_68_face_landmarks.dat" CACHE FILEPATH
    "dlib 68-landmark shape predictor (Debian libdlib-data)")
set(HEADBOOTH_HAAR_DIR "/usr/share/opencv4/haarcascades" CACHE PATH
    "OpenCV Haar cascades (Debian opencv-data)")
