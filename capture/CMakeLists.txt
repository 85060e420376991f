# headbooth::capture — see docs/architecture.md §1. Sources: capture/src/**/*.cpp, headers
# capture/include/headbooth/capture/. Backends: v4l2 (always), fixture (always), libcamera
# (HEADBOOTH_WITH_LIBCAMERA and the package found), GPIO through libgpiod 1.6 and a sim backend.
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
set(HEADBOOTH_CAPTURE_LIBCAMERA OFF)
if(HEADBOOTH_WITH_LIBCAMERA)
    pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
    if(LIBCAMERA_FOUND)
        set(HEADBOOTH_CAPTURE_LIBCAMERA ON)
    else()
        message(WARNING "HEADBOOTH_WITH_LIBCAMERA is ON but libcamera (libcamera-dev) was not found: "
                        "building without the libcamera camera backend")
    endif()
endif()
set(HEADBOOTH_CAPTURE_LIBCAMERA ${HEADBOOTH_CAPTURE_LIBCAMERA} PARENT_SCOPE)

file(GLOB_RECURSE HEADBOOTH_CAPTURE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(HEADBOOTH_CAPTURE_LIBCAMERA)
    list(FILTER HEADBOOTH_CAPTURE_SOURCES EXCLUDE REGEX "/src/nolibcamera/")
else()
    list(FILTER HEADBOOTH_CAPTURE_SOURCES EXCLUDE REGEX "/src/libcamera/")
endif()
add_library(headbooth_capture ${HEADBOOTH_CAPTURE_SOURCES})
add_library(headbooth::capture ALIAS headbooth_capture)
target_include_directories(headbooth_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(headbooth_capture
    PUBLIC headbooth::config headbooth::pipeline_core Threads::Threads nlohmann_json::nlohmann_json
    PRIVATE PkgConfig::GPIOD PkgConfig::TURBOJPEG spdlog::spdlog)
if(HEADBOOTH_CAPTURE_LIBCAMERA)
    target_link_libraries(headbooth_capture PRIVATE PkgConfig::LIBCAMERA)
    target_compile_definitions(headbooth_capture PUBLIC HEADBOOTH_HAVE_LIBCAMERA=1)
endif()
message(STATUS "  capture: libcamera backend ${HEADBOOTH_CAPTURE_LIBCAMERA} (libcamera ${LIBCAMERA_VERSION}), libgpiod ${GPIOD_VERSION}")
