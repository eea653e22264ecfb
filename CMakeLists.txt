# moodcam: real-time facial expression transformation camera firmware.
cmake_minimum_required(VERSION 3.25)
project(moodcam VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(MOODCAM_BUILD_TESTS "Build the tests" ON)
option(MOODCAM_BUILD_BENCH "Build moodcam-bench" ON)
option(MOODCAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(cmake/backends.cmake)
moodcam_backend(LIBCAMERA "libcamera capture" PKG libcamera)
moodcam_backend(DRM "DRM/KMS and GBM output" PKG libdrm gbm)
moodcam_backend(GLES "EGL/GLES compositor" PKG egl glesv2 gbm)
moodcam_backend(GPIOD "libgpiod buttons" PKG libgpiod)
moodcam_backend(SYSTEMD "systemd notify and journal" PKG libsystemd)

add_compile_options(-Wall -Wextra -Wno-psabi)
if(MOODCAM_SANITIZE)
  # -O1: unoptimised Eigen is hundreds of times slower (the fit and appearance tests would take
  # hours); assertions stay on, and -O1 is what the sanitizers' authors recommend.
  add_compile_options(-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio objdetect dnn)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)

add_subdirectory(core)
add_subdirectory(platform)
add_subdirectory(firmware)
add_subdirectory(tools)
if(MOODCAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

include(cmake/packaging.cmake)
moodcam_backend_summary()
