# One test binary per module: tests/<module>/CMakeLists.txt. Labels: unit, integration, e2e,
# render (and capture, batch for those modules' tests). Helpers in tests/cmake/. The libFuzzer
# targets in tests/fuzz/ are built only by the HEADBOOTH_FUZZ configuration (make fuzz).
include(GoogleTest)
include(${CMAKE_CURRENT_SOURCE_DIR}/cmake/HeadboothTest.cmake)
file(GLOB _test_dirs LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_dir IN LISTS _test_dirs)
    get_filename_component(_leaf ${_dir} NAME)
    if(IS_DIRECTORY ${_dir} AND EXISTS ${_dir}/CMakeLists.txt AND NOT _leaf STREQUAL "fuzz")
        add_subdirectory(${_dir})
    endif()
endforeach()
