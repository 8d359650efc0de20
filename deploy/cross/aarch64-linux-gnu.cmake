# Cross-compiling coop for Debian 12 arm64 (the robots' Raspberry Pi 4) against a sysroot of Debian's arm64
# packages (deploy/cross/build-arm64.sh makes it). Usage:
#   cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=deploy/cross/aarch64-linux-gnu.cmake -DCOOP_ARM64_SYSROOT=/path/to/sysroot
# Tests run through qemu-user (CMAKE_CROSSCOMPILING_EMULATOR); idlc is the build machine's (Debian's
# CycloneDDS config looks for it outside the sysroot when cross-compiling).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(COOP_ARM64_SYSROOT "" CACHE PATH "the arm64 sysroot (deploy/cross/build-arm64.sh)")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES COOP_ARM64_SYSROOT)  # try_compile projects read this file too
if(NOT COOP_ARM64_SYSROOT OR NOT EXISTS "${COOP_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu")
  message(FATAL_ERROR "COOP_ARM64_SYSROOT='${COOP_ARM64_SYSROOT}' is not an arm64 sysroot (make one with deploy/cross/build-arm64.sh)")
endif()
set(CMAKE_SYSROOT ${COOP_ARM64_SYSROOT})
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
# scheduled for the Pi 4's core, the instruction set left at ARMv8-A (the package runs on any arm64 CPU)
set(COOP_ARM64_TUNE cortex-a72 CACHE STRING "-mtune= for the arm64 build (scheduling only, not the instruction set)")
set(CMAKE_C_FLAGS_INIT "-mtune=${COOP_ARM64_TUNE}")
set(CMAKE_CXX_FLAGS_INIT "-mtune=${COOP_ARM64_TUNE}")
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
set(CMAKE_CROSSCOMPILING_EMULATOR /usr/bin/qemu-aarch64-static -L ${COOP_ARM64_SYSROOT})
set(ENV{PKG_CONFIG_LIBDIR} "${COOP_ARM64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${COOP_ARM64_SYSROOT}/usr/lib/pkgconfig:${COOP_ARM64_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_SYSROOT_DIR} ${COOP_ARM64_SYSROOT})
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
