# Cross-compiling for Debian arm64 with Debian's cross toolchain (g++-aarch64-linux-gnu) against
# an arm64 root holding the -dev packages (scripts/cross-root; make deb-arm64).
# Programs built here (tests, gtest discovery) run under qemu-user with that root as prefix.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(HEADBOOTH_SYSROOT /var/tmp/headbooth-arm64-root CACHE PATH "arm64 root (scripts/cross-root)")
set(CMAKE_SYSROOT ${HEADBOOTH_SYSROOT})
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH ${HEADBOOTH_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(ENV{PKG_CONFIG_SYSROOT_DIR} ${HEADBOOTH_SYSROOT})
set(ENV{PKG_CONFIG_LIBDIR}
    "${HEADBOOTH_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${HEADBOOTH_SYSROOT}/usr/share/pkgconfig")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64-static -L ${HEADBOOTH_SYSROOT})
set(HEADBOOTH_DEB_ARCH arm64 CACHE STRING "Debian architecture")
