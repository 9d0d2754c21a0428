# Cross build for the robot PC (aarch64 Linux): Debian's cross compiler
# (crossbuild-essential-arm64) against an arm64 sysroot folder holding the
# robot's libraries, made by `toolchains/install-deps.sh --cross aarch64`.
#
#   cmake --preset cross-aarch64            (CMakePresets.json)
#   cmake -S . -B build/x -DCMAKE_TOOLCHAIN_FILE=toolchains/aarch64-linux-gnu.cmake \
#         [-DTSLAM_SYSROOT=/path/to/sysroot-arm64]
#
# The sysroot is TSLAM_SYSROOT (cache variable, else the environment variable
# of that name, else sysroot-arm64 beside the checkout). Target binaries run
# through qemu-aarch64 (CMAKE_CROSSCOMPILING_EMULATOR), so ctest on this
# build runs the real aarch64 executables.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

if(NOT TSLAM_SYSROOT)
  if(DEFINED ENV{TSLAM_SYSROOT} AND NOT "$ENV{TSLAM_SYSROOT}" STREQUAL "")
    set(TSLAM_SYSROOT "$ENV{TSLAM_SYSROOT}")
  else()
    get_filename_component(TSLAM_SYSROOT "${CMAKE_CURRENT_LIST_DIR}/../../sysroot-arm64" ABSOLUTE)
  endif()
endif()
set(TSLAM_SYSROOT "${TSLAM_SYSROOT}" CACHE PATH "arm64 sysroot (toolchains/install-deps.sh --cross aarch64)" FORCE)
if(NOT EXISTS "${TSLAM_SYSROOT}/usr/include/stdio.h")
  message(FATAL_ERROR "no arm64 sysroot at ${TSLAM_SYSROOT}: run `toolchains/install-deps.sh --cross aarch64` "
                      "(or set TSLAM_SYSROOT)")
endif()
# try_compile projects re-read this file: hand them the same sysroot.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES TSLAM_SYSROOT)

set(CMAKE_SYSROOT "${TSLAM_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH "${TSLAM_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)  # build tools are the host's
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# The host's pkg-config, reading only the sysroot's .pc files.
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${TSLAM_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR}
    "${TSLAM_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${TSLAM_SYSROOT}/usr/share/pkgconfig")
unset(ENV{PKG_CONFIG_PATH})

# binfmt_misc may be inactive: run target binaries (tests, test discovery)
# explicitly under qemu, with the sysroot as the dynamic loader's root.
find_program(TSLAM_QEMU_AARCH64 qemu-aarch64 REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${TSLAM_QEMU_AARCH64};-L;${TSLAM_SYSROOT}")
