cmake_minimum_required(VERSION 3.25)
project(headbooth VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Booth appliance: two photographs in, a textured 3D head out")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HEADBOOTH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(HEADBOOTH_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(HEADBOOTH_WITH_LIBCAMERA "Build the libcamera camera backend" ON)
option(HEADBOOTH_WITH_KMS "Build the DRM/KMS display surface" ON)
option(HEADBOOTH_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(HEADBOOTH_FUZZ "Build libFuzzer targets (needs clang)" OFF)
# Warnings as errors: on by default, so that developers' builds, CI's (`make test` insists on
# it) and the clang fuzz build all have the same flags and the shared compiler cache serves
# them all. Off by default in the sanitizer build, which is there for run-time errors: GCC's
# flow-based warnings (-Wmaybe-uninitialized, -Wstringop-*) there depend on -O1 and the
# instrumentation rather than on the code, so they are reported but not fatal.
if(HEADBOOTH_SANITIZE)
    set(HEADBOOTH_WERROR_DEFAULT OFF)
else()
    set(HEADBOOTH_WERROR_DEFAULT ON)
endif()
option(HEADBOOTH_WERROR "Compiler warnings (-Wall -Wextra -Wpedantic) are errors"
       ${HEADBOOTH_WERROR_DEFAULT})

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
    set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
if(HEADBOOTH_WERROR)
    add_compile_options(-Werror)
endif()
# The numerical code is written for the IEEE operations as spelt, without fused multiply-add
# (headbooth/pipeline/core/lanes.h says so of its vectors). GCC contracts a*b+c into one FMA
# wherever the target's base ISA has it (AArch64: fmadd, fmla), which x86-64's does not; so on
# such targets contraction is off, and an arm64 booth computes what an amd64 machine does.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64|ppc64|ppc64le|s390x)$")
    add_compile_options(-ffp-contract=off)
endif()
if(HEADBOOTH_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()
if(HEADBOOTH_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        message(FATAL_ERROR "HEADBOOTH_FUZZ needs clang (configure with CXX=clang++)")
    endif()
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
    add_link_options(-fsanitize=address,undefined)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(HeadboothDeps)
include(HeadboothVersion)

add_subdirectory(config)
add_subdirectory(pipeline)
add_subdirectory(capture)
add_subdirectory(display)
add_subdirectory(booth)
add_subdirectory(apps)
add_subdirectory(systemd)
include(HeadboothPackage)

if(HEADBOOTH_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(HEADBOOTH_FUZZ)
    add_subdirectory(tests/fuzz)
endif()
if(HEADBOOTH_BUILD_BENCH AND NOT HEADBOOTH_SANITIZE AND NOT HEADBOOTH_FUZZ)
    add_subdirectory(bench)
endif()

message(STATUS "")
message(STATUS "headbooth ${PROJECT_VERSION} (${HEADBOOTH_GIT_REVISION}) configuration:")
message(STATUS "  build type                 ${CMAKE_BUILD_TYPE}")
message(STATUS "  compiler                   ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
message(STATUS "  HEADBOOTH_BUILD_TESTS      ${HEADBOOTH_BUILD_TESTS}")
message(STATUS "  HEADBOOTH_BUILD_BENCH      ${HEADBOOTH_BUILD_BENCH}")
message(STATUS "  HEADBOOTH_WITH_LIBCAMERA   ${HEADBOOTH_WITH_LIBCAMERA}")
message(STATUS "  HEADBOOTH_WITH_KMS         ${HEADBOOTH_WITH_KMS}")
message(STATUS "  HEADBOOTH_SANITIZE         ${HEADBOOTH_SANITIZE}")
message(STATUS "  HEADBOOTH_FUZZ             ${HEADBOOTH_FUZZ}")
message(STATUS "  HEADBOOTH_WERROR           ${HEADBOOTH_WERROR}")
message(STATUS "  ccache                     ${CCACHE_PROGRAM}")
message(STATUS "")
