# CPACK_PROJECT_CONFIG_FILE of a cross build: dpkg-shlibdeps on the build machine cannot see the
# target root's libraries, so make deb-arm64 runs it inside that root (scripts/cross-shlibdeps)
# and this adds its result to Depends when cpack runs.
if(EXISTS "${CPACK_HEADBOOTH_CROSS_SHLIBDEPS_FILE}")
    file(READ "${CPACK_HEADBOOTH_CROSS_SHLIBDEPS_FILE}" _shlibs)
    string(STRIP "${_shlibs}" _shlibs)
    set(CPACK_DEBIAN_PACKAGE_DEPENDS "${CPACK_DEBIAN_PACKAGE_DEPENDS}, ${_shlibs}")
else()
    message(FATAL_ERROR "no ${CPACK_HEADBOOTH_CROSS_SHLIBDEPS_FILE}: run scripts/cross-shlibdeps first")
endif()
