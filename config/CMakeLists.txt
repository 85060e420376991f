# headbooth::config — TOML loading, typed config structs, validation, logging, version.
file(GLOB_RECURSE HEADBOOTH_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

set(_version_cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_custom_target(headbooth_version
    COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${_version_cpp}
            -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake
    BYPRODUCTS ${_version_cpp}
    COMMENT "" VERBATIM)

add_library(headbooth_config ${HEADBOOTH_CONFIG_SOURCES} ${_version_cpp})
add_library(headbooth::config ALIAS headbooth_config)
add_dependencies(headbooth_config headbooth_version)
target_include_directories(headbooth_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(headbooth_config PUBLIC PkgConfig::TOMLPP spdlog::spdlog nlohmann_json::nlohmann_json)
