# CMake toolchain: cross-build moodcam for 64-bit Raspberry Pi OS (Cortex-A72 / A76) with Debian's GCC 12.
#
#   tools/setup.sh --aarch64          # once: builds build/sysroot-arm64/
#   cmake -S . -B build/arm64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=toolchains/aarch64-linux-gnu.cmake
#   cmake --build build/arm64 && ctest --test-dir build/arm64      # tests run under qemu-aarch64
#
# Sysroot: -DMOODCAM_SYSROOT=<dir>, else $MOODCAM_SYSROOT, else <repo>/build/sysroot-arm64.
# CPU emulated by ctest: $MOODCAM_QEMU_CPU at test time (default cortex-a72 = Pi 4; cortex-a76 = Pi 5).

set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)

# --- sysroot ---------------------------------------------------------------------------------------
if(NOT MOODCAM_SYSROOT)
  if(NOT "$ENV{MOODCAM_SYSROOT}" STREQUAL "")
    set(_moodcam_sysroot "$ENV{MOODCAM_SYSROOT}")
  else()
    set(_moodcam_sysroot "${CMAKE_CURRENT_LIST_DIR}/../build/sysroot-arm64")
  endif()
  get_filename_component(_moodcam_sysroot "${_moodcam_sysroot}" ABSOLUTE)
  set(MOODCAM_SYSROOT "${_moodcam_sysroot}" CACHE PATH "arm64 sysroot (made by tools/setup.sh --aarch64)")
  unset(_moodcam_sysroot)
endif()
# try_compile() projects read this file again without our cache: hand the variable on.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES MOODCAM_SYSROOT)

if(NOT EXISTS "${MOODCAM_SYSROOT}/usr/include/stdio.h")
  message(FATAL_ERROR "arm64 sysroot not found or incomplete: ${MOODCAM_SYSROOT}\n"
                      "Run tools/setup.sh --aarch64, or point MOODCAM_SYSROOT at a sysroot.")
endif()

set(CMAKE_SYSROOT "${MOODCAM_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH "${MOODCAM_SYSROOT}")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER) # build tools (pkg-config, python) come from the host
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# --- pkg-config: the host binary, the sysroot's .pc files ------------------------------------------
set(ENV{PKG_CONFIG_SYSROOT_DIR} "${MOODCAM_SYSROOT}")
set(ENV{PKG_CONFIG_LIBDIR}
    "${MOODCAM_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${MOODCAM_SYSROOT}/usr/share/pkgconfig")
set(ENV{PKG_CONFIG_PATH} "")
# Treat the sysroot's system folders as system folders: otherwise pkg-config reports
# -I<sysroot>/usr/include, which breaks libstdc++'s #include_next <stdlib.h> when used verbatim.
set(ENV{PKG_CONFIG_SYSTEM_INCLUDE_PATH} "${MOODCAM_SYSROOT}/usr/include")
set(ENV{PKG_CONFIG_SYSTEM_LIBRARY_PATH}
    "${MOODCAM_SYSROOT}/usr/lib/aarch64-linux-gnu:${MOODCAM_SYSROOT}/lib/aarch64-linux-gnu")

# --- BLAS / LAPACK -----------------------------------------------------------------------------------
# The sysroot is only extracted, so the update-alternatives links libblas.so.3 / liblapack.so.3 (needed
# by libopencv_core) do not exist; the real files live in blas/ and lapack/. The linker needs them to
# resolve OpenCV's dependencies; qemu-aarch64.sh passes the same folders as LD_LIBRARY_PATH at run time.
set(_moodcam_rpath_link
    "-Wl,-rpath-link,${MOODCAM_SYSROOT}/usr/lib/aarch64-linux-gnu/blas:${MOODCAM_SYSROOT}/usr/lib/aarch64-linux-gnu/lapack")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_moodcam_rpath_link}")
set(CMAKE_SHARED_LINKER_FLAGS_INIT "${_moodcam_rpath_link}")
set(CMAKE_MODULE_LINKER_FLAGS_INIT "${_moodcam_rpath_link}")
unset(_moodcam_rpath_link)

# --- running target binaries (add_test, gtest_discover_tests, add_custom_command) --------------------
# env pins the wrapper to the sysroot chosen here even when MOODCAM_SYSROOT is not exported at test time.
set(CMAKE_CROSSCOMPILING_EMULATOR
    "/usr/bin/env;MOODCAM_SYSROOT=${MOODCAM_SYSROOT};${CMAKE_CURRENT_LIST_DIR}/qemu-aarch64.sh")
