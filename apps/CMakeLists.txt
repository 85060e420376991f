add_subdirectory(headbooth)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/headboothd/CMakeLists.txt)
    add_subdirectory(headboothd)
endif()
