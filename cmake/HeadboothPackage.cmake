# The Debian binary package (`make deb`): CPack's DEB generator over the project's own install
# rules (docs/package.md says why CPack and not a debian/ directory). Configure with
# -DCMAKE_INSTALL_PREFIX=/usr (make deb does, in its own build tree) so that the units name
# /usr/bin and the example configuration lands in /etc/headbooth.
include(GNUInstallDirs)
set(_deb ${CMAKE_SOURCE_DIR}/packaging/deb)

set(HEADBOOTH_DEB_RELEASE 1 CACHE STRING "Debian revision of the package (version-RELEASE)")
set(HEADBOOTH_DEB_ARCH "" CACHE STRING "Debian architecture (default: dpkg --print-architecture)")
if(NOT HEADBOOTH_DEB_ARCH)
    execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE HEADBOOTH_DEB_ARCH
                    OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()

# Installed files beyond the binaries and systemd/: the example configuration (a conffile), the
# udev rule for the gpio group, the operator's documentation and the Debian doc files.
install(FILES ${CMAKE_SOURCE_DIR}/config/examples/headbooth.toml
        DESTINATION ${CMAKE_INSTALL_FULL_SYSCONFDIR}/headbooth)
set(HEADBOOTH_UDEV_RULESDIR /lib/udev/rules.d CACHE PATH "udev rules directory")
install(FILES ${_deb}/60-headbooth-gpio.rules DESTINATION ${HEADBOOTH_UDEV_RULESDIR})
install(FILES ${CMAKE_SOURCE_DIR}/docs/operator.md ${CMAKE_SOURCE_DIR}/docs/batch.md
              ${CMAKE_SOURCE_DIR}/docs/config.md ${CMAKE_SOURCE_DIR}/docs/cli.md
              ${_deb}/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
# string(TIMESTAMP) honours SOURCE_DATE_EPOCH, for reproducible packages.
string(TIMESTAMP _date "%a, %d %b %Y %H:%M:%S +0000" UTC)
# No mail address is published for the project: .invalid (RFC 2606) says so.
set(HEADBOOTH_DEB_MAINTAINER "headbooth maintainers <headbooth@booth.invalid>" CACHE STRING
    "Maintainer field and changelog signature of the package")
set(_changelog ${CMAKE_BINARY_DIR}/packaging/changelog.Debian)
file(WRITE ${_changelog}
    "headbooth (${PROJECT_VERSION}-${HEADBOOTH_DEB_RELEASE}) bookworm; urgency=medium\n\n"
    "  * Built from git ${HEADBOOTH_GIT_REVISION}.\n\n"
    " -- ${HEADBOOTH_DEB_MAINTAINER}  ${_date}\n")
add_custom_command(OUTPUT ${_changelog}.gz
    COMMAND gzip -9nfk ${_changelog}
    DEPENDS ${_changelog} VERBATIM)
add_custom_target(headbooth_deb_changelog ALL DEPENDS ${_changelog}.gz)
install(FILES ${_changelog}.gz DESTINATION ${CMAKE_INSTALL_DOCDIR})

# conffiles: every file the package puts under /etc.
file(WRITE ${CMAKE_BINARY_DIR}/packaging/conffiles
     "${CMAKE_INSTALL_FULL_SYSCONFDIR}/headbooth/headbooth.toml\n")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME headbooth)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX ${CMAKE_INSTALL_PREFIX})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "photo booth appliance: two photographs in, a textured 3D head out")
# The synopsis line is CPACK_PACKAGE_DESCRIPTION_SUMMARY; this is the extended description.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION
    "headboothd runs the booth (button, countdown, flash capture of a front and a
profile photograph, the head built and shown turning); headbooth is the
command line for processing, rendering, configuration and the nightly batch.
.
Visitors' sessions are stored under /var/lib/headbooth. Removing the package
keeps them (and the configuration in /etc/headbooth); purging it deletes the
session store. Installing enables and starts nothing: see
/usr/share/doc/headbooth/operator.md.")
set(CPACK_DEBIAN_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_DEBIAN_PACKAGE_RELEASE ${HEADBOOTH_DEB_RELEASE})
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${HEADBOOTH_DEB_ARCH})
set(CPACK_DEBIAN_PACKAGE_MAINTAINER ${HEADBOOTH_DEB_MAINTAINER})
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Shared libraries from dpkg-shlibdeps; the rest is what is opened at run time: Mesa's EGL
# vendor library and its llvmpipe/DRI drivers (through libglvnd), the DejaVu fonts of the booth
# screen, dlib's landmark model and OpenCV's Haar cascades; systemd runs the maintainer scripts'
# sysusers/tmpfiles and the units; procps has /bin/kill, the daemon unit's ExecReload.
set(HEADBOOTH_DEB_RUNTIME_DEPENDS
    "systemd, procps, libegl-mesa0, libgl1-mesa-dri, fonts-dejavu-core, libdlib-data, opencv-data")
set(CPACK_DEBIAN_PACKAGE_DEPENDS ${HEADBOOTH_DEB_RUNTIME_DEPENDS})
if(CMAKE_CROSSCOMPILING)
    set(HEADBOOTH_CROSS_SHLIBDEPS_FILE ${CMAKE_BINARY_DIR}/packaging/shlibdeps.txt)
    set(CPACK_PROJECT_CONFIG_FILE ${CMAKE_SOURCE_DIR}/cmake/HeadboothCPackShlibs.cmake)
    set(CPACK_HEADBOOTH_CROSS_SHLIBDEPS_FILE ${HEADBOOTH_CROSS_SHLIBDEPS_FILE})
else()
    set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
endif()
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${CMAKE_BINARY_DIR}/packaging/conffiles ${_deb}/postinst ${_deb}/prerm ${_deb}/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)
set(CPACK_PACKAGE_DIRECTORY ${CMAKE_BINARY_DIR}/package)
include(CPack)
