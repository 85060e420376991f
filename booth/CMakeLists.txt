# headbooth::booth — see docs/architecture.md §1. Sources: booth/src/**/*.cpp, headers
# booth/include/headbooth/booth/.
file(GLOB_RECURSE HEADBOOTH_BOOTH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(HEADBOOTH_BOOTH_SOURCES)
    add_library(headbooth_booth ${HEADBOOTH_BOOTH_SOURCES})
    target_include_directories(headbooth_booth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
else()
    add_library(headbooth_booth INTERFACE)
endif()
add_library(headbooth::booth ALIAS headbooth_booth)
if(HEADBOOTH_BOOTH_SOURCES)
    target_link_libraries(headbooth_booth PUBLIC headbooth::config headbooth::pipeline
        headbooth::capture headbooth::display PkgConfig::SYSTEMD Threads::Threads)
endif()
