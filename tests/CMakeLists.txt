# Tests mirror the tree. Every test has a timeout; LABELS qemu marks those safe under qemu-aarch64.
find_package(GTest REQUIRED)
include(GoogleTest)

# moodcam_test(NAME SOURCES ... LIBS ... [LABELS ...] [ENV ...])
function(moodcam_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;LIBS;LABELS;ENV" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MOODCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MOODCAM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}" SKIP_RETURN_CODE 77 ENVIRONMENT "${ARG_ENV}")
endfunction()

# A wrapper for running our own binaries from a test: under cross builds, the emulator.
set(MOODCAM_EXEC_WRAPPER "")
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(GET CMAKE_CROSSCOMPILING_EMULATOR 0 MOODCAM_EXEC_WRAPPER)
endif()

add_library(moodcam_test_support STATIC support/run_process.cpp support/temp_dir.cpp)
target_include_directories(moodcam_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(moodcam_test_support PRIVATE MOODCAM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

moodcam_test(core_base_test
  SOURCES core/base/color_convert_test.cpp core/base/fixed_vector_test.cpp core/base/frame_pool_test.cpp
          core/base/image_test.cpp core/base/status_test.cpp core/base/expression_test.cpp
  LIBS moodcam_core ${OpenCV_LIBS}
  LABELS "core;qemu")
target_include_directories(core_base_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(core_pipeline_test
  SOURCES core/pipeline/duration_series_test.cpp core/pipeline/pipeline_test.cpp
  LIBS moodcam_core moodcam_platform_fake
  LABELS "core;qemu")

moodcam_test(platform_fake_test
  SOURCES platform/fake/fake_camera_test.cpp platform/fake/recording_sink_test.cpp
  LIBS moodcam_platform_fake
  LABELS "platform;qemu")

moodcam_test(platform_file_test
  SOURCES platform/file/file_io_test.cpp
  LIBS moodcam_platform_file moodcam_test_support ${OpenCV_LIBS}
  LABELS "platform;qemu")
target_include_directories(platform_file_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(firmware_test
  SOURCES firmware/config_test.cpp firmware/options_test.cpp firmware/frame_loop_test.cpp
          firmware/platform_factory_test.cpp firmware/stats_report_test.cpp
  LIBS moodcam_firmware moodcam_test_support PkgConfig::TOMLPP
  LABELS "firmware;qemu")

# Counts every operator new in the process; its own binary so nothing else is counted.
moodcam_test(frame_loop_alloc_test
  SOURCES firmware/frame_loop_alloc_test.cpp
  LIBS moodcam_firmware
  LABELS "firmware;qemu")

moodcam_test(moodcam_cli_test
  SOURCES firmware/moodcam_cli_test.cpp
  LIBS moodcam_test_support ${OpenCV_LIBS}
  LABELS "firmware;cli;qemu"
  TIMEOUT 300
  ENV "MOODCAM_EXEC_WRAPPER=${MOODCAM_EXEC_WRAPPER}")
target_include_directories(moodcam_cli_test PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(moodcam_cli_test moodcam)
