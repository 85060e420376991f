# headbooth::display — EGL + OpenGL ES 3.0 renderer, headless and DRM/KMS surfaces, booth screens,
# the display thread (docs/architecture.md §7). Sources: display/src/**/*.cpp, headers
# display/include/headbooth/display/. Debian packages: scripts/deps/display.txt.
file(GLOB_RECURSE HEADBOOTH_DISPLAY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(headbooth_display ${HEADBOOTH_DISPLAY_SOURCES})
add_library(headbooth::display ALIAS headbooth_display)
target_include_directories(headbooth_display PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)

pkg_check_modules(HB_EGL REQUIRED IMPORTED_TARGET GLOBAL egl)
pkg_check_modules(HB_GLES REQUIRED IMPORTED_TARGET GLOBAL glesv2)
pkg_check_modules(HB_FREETYPE REQUIRED IMPORTED_TARGET freetype2)
target_link_libraries(headbooth_display
    PUBLIC headbooth::config headbooth::pipeline_core Threads::Threads
    PRIVATE PkgConfig::HB_EGL PkgConfig::HB_GLES PkgConfig::HB_FREETYPE)

set(HEADBOOTH_FONT "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf" CACHE FILEPATH
    "Default booth screen font (Debian fonts-dejavu-core)")
set(HEADBOOTH_FONT_BOLD "/usr/share/fonts/truetype/dejavu/DejaVuSans-Bold.ttf" CACHE FILEPATH
    "Bold booth screen font for titles (Debian fonts-dejavu-core)")
target_compile_definitions(headbooth_display PRIVATE HEADBOOTH_FONT="${HEADBOOTH_FONT}"
    HEADBOOTH_FONT_BOLD="${HEADBOOTH_FONT_BOLD}")

if(HEADBOOTH_WITH_KMS)
    pkg_check_modules(HB_DRM REQUIRED IMPORTED_TARGET libdrm)
    pkg_check_modules(HB_GBM REQUIRED IMPORTED_TARGET gbm)
    target_link_libraries(headbooth_display PRIVATE PkgConfig::HB_DRM PkgConfig::HB_GBM)
    target_compile_definitions(headbooth_display PUBLIC HEADBOOTH_WITH_KMS=1)
endif()
