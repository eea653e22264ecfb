# Tests mirror the tree. Every test has a timeout. LABEL qemu marks those safe under qemu-aarch64
# (compute and logic); LABEL host those that need this machine (EGL, libcamera). One label each:
# gtest_discover_tests cannot pass list-valued properties.
find_package(GTest REQUIRED)
include(GoogleTest)

# moodcam_test(NAME SOURCES ... LIBS ... LABEL qemu|host [ENV VAR=VALUE] [TIMEOUT s])
function(moodcam_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT;LABEL;ENV" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    MOODCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MOODCAM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
    MOODCAM_MODEL_DIR="${MOODCAM_MODEL_DIR}"
    MOODCAM_ASSET_DIR="${MOODCAM_ASSET_DIR}")
  gtest_discover_tests(${name}
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS ${ARG_LABEL} SKIP_RETURN_CODE 77 ENVIRONMENT "${ARG_ENV}"
               SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endfunction()

# Tests that start our own binaries go through the emulator in cross builds.
# (The child inherits MOODCAM_SYSROOT from the emulated test, which the emulator entry sets.)
set(MOODCAM_CHILD_ENV "")
if(CMAKE_CROSSCOMPILING)
  set(MOODCAM_CHILD_ENV "MOODCAM_EXEC_WRAPPER=${PROJECT_SOURCE_DIR}/toolchains/qemu-aarch64.sh")
endif()

# Statistical acceptance runs and the offline host tools' tests (trainer, demo clip): built and
# run in the native Release build only. Under the sanitizers they would take many minutes for
# code that never runs on the box, and a cross build cannot run them at all.
set(MOODCAM_RELEASE_HOST_TESTS OFF)
if(NOT CMAKE_CROSSCOMPILING AND NOT MOODCAM_SANITIZE)
  set(MOODCAM_RELEASE_HOST_TESTS ON)
endif()

add_library(moodcam_test_support STATIC support/run_process.cpp support/temp_dir.cpp)
# Replaces the global operator new (counting): only for the binaries that assert "allocates nothing".
add_library(moodcam_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(moodcam_alloc_counter PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(moodcam_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(moodcam_test_support PRIVATE MOODCAM_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

moodcam_test(core_base_test
  SOURCES core/base/color_convert_test.cpp core/base/fixed_vector_test.cpp core/base/frame_pool_test.cpp
          core/base/image_test.cpp core/base/status_test.cpp core/base/expression_test.cpp
  LIBS moodcam_core ${OpenCV_LIBS}
  LABEL qemu)
target_include_directories(core_base_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(core_pipeline_test
  SOURCES core/pipeline/duration_series_test.cpp core/pipeline/pipeline_test.cpp
  LIBS moodcam_core moodcam_platform_fake
  LABEL qemu)

moodcam_test(core_nn_test
  SOURCES core/nn/kernels_test.cpp core/nn/mlp_test.cpp core/nn/model_file_test.cpp
  LIBS moodcam_core
  LABEL qemu
  TIMEOUT 300)

moodcam_test(core_composite_test
  SOURCES core/composite/composite_test.cpp
  LIBS moodcam_core
  LABEL qemu)

moodcam_test(cpu_compositor_test
  SOURCES platform/vision/cpu_compositor_test.cpp
  LIBS moodcam_core moodcam_platform_vision ${OpenCV_LIBS}
  LABEL qemu)
target_include_directories(cpu_compositor_test PRIVATE ${OpenCV_INCLUDE_DIRS})

if(TARGET moodcam_platform_gles)
  moodcam_test(gles_compositor_test
    SOURCES platform/gles/gles_compositor_test.cpp
    LIBS moodcam_alloc_counter moodcam_platform_gles moodcam_platform_vision moodcam_core ${OpenCV_LIBS}
    LABEL host
    TIMEOUT 300)
  target_include_directories(gles_compositor_test PRIVATE ${OpenCV_INCLUDE_DIRS})
  if(TARGET moodcam-models)
    add_dependencies(gles_compositor_test moodcam-models)
  endif()
endif()

moodcam_test(core_transform_test
  SOURCES core/transform/expression_mapper_test.cpp core/transform/temporal_transform_test.cpp
          core/transform/transform_stage_test.cpp
  LIBS moodcam_alloc_counter moodcam_core
  LABEL qemu)

# Needs the converted model (native build) and the test photos (tools/setup.sh).
moodcam_test(landmark_accuracy_test
  SOURCES core/face/landmark_accuracy_test.cpp
  LIBS moodcam_core moodcam_platform_vision moodcam_opencv_baseline ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 900)
target_include_directories(landmark_accuracy_test PRIVATE ${OpenCV_INCLUDE_DIRS})
if(TARGET moodcam-models)
  add_dependencies(landmark_accuracy_test moodcam-models)
endif()

# Needs the converted detector model (native build) and the test photos (tools/setup.sh). Counts
# operator new: its own binary.
moodcam_test(cnn_face_detector_test
  SOURCES core/face/cnn_face_detector_test.cpp
  LIBS moodcam_alloc_counter moodcam_core moodcam_platform_vision ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 900)
target_include_directories(cnn_face_detector_test PRIVATE ${OpenCV_INCLUDE_DIRS})
if(TARGET moodcam-detector-model)
  add_dependencies(cnn_face_detector_test moodcam-detector-model moodcam-models)
endif()

# Real faces against upstream face-api's figures: needs the converted model (native build), the test
# photos (tools/setup.sh) and ../shared/faces; a host test (the reference is read with nlohmann-json).
find_package(nlohmann_json 3 QUIET)
if(nlohmann_json_FOUND AND NOT CMAKE_CROSSCOMPILING)
  moodcam_test(real_face_landmarks_test
    SOURCES core/face/real_face_landmarks_test.cpp
    LIBS moodcam_core moodcam_platform_vision nlohmann_json::nlohmann_json ${OpenCV_LIBS}
    TIMEOUT 600)
  target_include_directories(real_face_landmarks_test PRIVATE ${OpenCV_INCLUDE_DIRS})
  if(TARGET moodcam-models)
    add_dependencies(real_face_landmarks_test moodcam-models)
  endif()
endif()

moodcam_test(face_tracker_test
  SOURCES core/face/face_tracker_test.cpp
  LIBS moodcam_alloc_counter moodcam_core moodcam_platform_vision ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 600)
target_include_directories(face_tracker_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(core_render_test
  SOURCES core/render/rasterizer_test.cpp
  LIBS moodcam_alloc_counter moodcam_core
  LABEL qemu)

moodcam_test(core_fit_test
  SOURCES core/fit/appearance_test.cpp core/fit/box_qp_test.cpp core/fit/face_model_test.cpp core/fit/face_fitter_test.cpp
          core/fit/fit_stage_test.cpp core/fit/landmark_spread_test.cpp
  LIBS moodcam_alloc_counter moodcam_core moodcam_synthetic_face
  LABEL qemu
  TIMEOUT 900)
if(TARGET moodcam-models)
  add_dependencies(core_fit_test moodcam-models)
endif()

# The expression-mapping training tools: data, trainer, CLI. Host tools: not run under qemu.
if(MOODCAM_RELEASE_HOST_TESTS)
  moodcam_test(tools_train_test
    SOURCES tools/train/expression_data_test.cpp tools/train/cyclegan_test.cpp tools/train/int8_rounding_test.cpp
    LIBS moodcam_train
    LABEL host
    TIMEOUT 300)
  moodcam_test(moodcam_train_cli_test
    SOURCES tools/train/moodcam_train_cli_test.cpp
    LIBS moodcam_test_support moodcam_train
    LABEL host
    TIMEOUT 300)
  add_dependencies(moodcam_train_cli_test moodcam-train)
endif()

# The shipped expression maps against the linear baseline on held-out synthetic speech.
if(MOODCAM_RELEASE_HOST_TESTS)
  moodcam_test(expression_mapping_acceptance_test
    SOURCES tools/train/expression_mapping_acceptance_test.cpp
    LIBS moodcam_train
    LABEL host
    TIMEOUT 300)
  if(TARGET moodcam-models)
    add_dependencies(expression_mapping_acceptance_test moodcam-models)
  endif()
endif()

# The statistical acceptance run of the fit (Release, this machine): 100 synthetic people.
if(MOODCAM_RELEASE_HOST_TESTS)
  moodcam_test(face_fit_acceptance_test
    SOURCES core/fit/face_fit_acceptance_test.cpp
    LIBS moodcam_core moodcam_synthetic_face
    LABEL host
    TIMEOUT 900)
  if(TARGET moodcam-models)
    add_dependencies(face_fit_acceptance_test moodcam-models)
  endif()
endif()

moodcam_test(one_euro_filter_test
  SOURCES core/face/one_euro_filter_test.cpp
  LIBS moodcam_core
  LABEL qemu)

moodcam_test(platform_vision_test
  SOURCES platform/vision/cascade_face_detector_test.cpp
  LIBS moodcam_platform_vision moodcam_test_support ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 300)
target_include_directories(platform_vision_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(moodcam_landmarks_cli_test
  SOURCES tools/moodcam_landmarks_cli_test.cpp
  LIBS moodcam_core moodcam_test_support ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 300
  ENV "${MOODCAM_CHILD_ENV}")
target_include_directories(moodcam_landmarks_cli_test PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(moodcam_landmarks_cli_test moodcam-landmarks)

moodcam_test(moodcam_track_cli_test
  SOURCES tools/moodcam_track_cli_test.cpp
  LIBS moodcam_test_support ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 300
  ENV "${MOODCAM_CHILD_ENV}")
target_include_directories(moodcam_track_cli_test PRIVATE ${OpenCV_INCLUDE_DIRS})
add_dependencies(moodcam_track_cli_test moodcam-track moodcam-landmarks)

# sd_notify through a real AF_UNIX socket (skips when built without libsystemd).
moodcam_test(service_watchdog_test
  SOURCES firmware/service_watchdog_test.cpp
  LIBS moodcam_firmware
  LABEL qemu)

moodcam_test(health_check_test
  SOURCES tools/health_check_test.cpp
  LIBS moodcam_health_check moodcam_test_support
  LABEL qemu
  ENV "${MOODCAM_CHILD_ENV}")
add_dependencies(health_check_test moodcam-health)

moodcam_test(platform_v4l2_test
  SOURCES platform/v4l2/v4l2_output_sink_test.cpp
  LIBS moodcam_platform_v4l2
  LABEL qemu)

# Counts operator new over the YUYV read path: its own binary.
moodcam_test(platform_v4l2_camera_test
  SOURCES platform/v4l2/v4l2_camera_source_test.cpp
  LIBS moodcam_alloc_counter moodcam_platform_v4l2 ${OpenCV_LIBS}
  LABEL qemu)
target_include_directories(platform_v4l2_camera_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(core_camera_test
  SOURCES core/camera/reconnect_policy_test.cpp
  LIBS moodcam_core
  LABEL qemu)

moodcam_test(core_input_test
  SOURCES core/input/button_press_test.cpp core/input/button_actions_test.cpp
  LIBS moodcam_core
  LABEL qemu)

if(TARGET moodcam_platform_gpio)
  moodcam_test(platform_gpio_test
    SOURCES platform/gpio/gpiod_buttons_test.cpp
    LIBS moodcam_platform_gpio
    LABEL qemu)
endif()

# libcamera's CameraManager spins forever under qemu-user: host only.
if(TARGET moodcam_platform_libcamera)
  moodcam_test(platform_libcamera_test
    SOURCES platform/libcamera/libcamera_source_test.cpp
    LIBS moodcam_platform_libcamera
    LABEL host
    TIMEOUT 60)
endif()

if(TARGET moodcam_platform_drm)
  moodcam_test(platform_drm_test
    SOURCES platform/drm/drm_sink_test.cpp
    LIBS moodcam_alloc_counter moodcam_platform_drm
    LABEL qemu)
endif()

# Real webcam, loopback and display: run where they exist, skip with the reason elsewhere.
set(MOODCAM_DEVICE_LIBS moodcam_platform_v4l2)
if(TARGET moodcam_platform_drm)
  list(APPEND MOODCAM_DEVICE_LIBS moodcam_platform_drm)
endif()
moodcam_test(real_devices_test
  SOURCES platform/devices/real_devices_test.cpp
  LIBS ${MOODCAM_DEVICE_LIBS}
  LABEL host
  TIMEOUT 60)

moodcam_test(platform_fake_test
  SOURCES platform/fake/fake_camera_test.cpp platform/fake/recording_sink_test.cpp
  LIBS moodcam_platform_fake
  LABEL qemu)

moodcam_test(platform_file_test
  SOURCES platform/file/file_io_test.cpp platform/file/output_file_test.cpp
  LIBS moodcam_platform_file moodcam_test_support ${OpenCV_LIBS}
  LABEL qemu)
target_include_directories(platform_file_test PRIVATE ${OpenCV_INCLUDE_DIRS})

moodcam_test(firmware_test
  SOURCES firmware/config_test.cpp firmware/options_test.cpp firmware/frame_loop_test.cpp
          firmware/platform_factory_test.cpp firmware/stats_report_test.cpp firmware/frame_queue_test.cpp
          firmware/paced_source_test.cpp firmware/service_monitor_test.cpp firmware/resilient_source_test.cpp
          firmware/fitted_source_test.cpp
  LIBS moodcam_firmware moodcam_test_support PkgConfig::TOMLPP ${OpenCV_LIBS}
  LABEL qemu)
target_include_directories(firmware_test PRIVATE ${OpenCV_INCLUDE_DIRS})

# Counts every operator new in the process; its own binary so nothing else is counted.
moodcam_test(frame_loop_alloc_test
  SOURCES firmware/frame_loop_alloc_test.cpp
  LIBS moodcam_alloc_counter moodcam_firmware ${OpenCV_LIBS}
  LABEL qemu)
target_include_directories(frame_loop_alloc_test PRIVATE ${OpenCV_INCLUDE_DIRS})

# The transform end to end on the demo clip (firmware binary + landmark stage on its output).
if(MOODCAM_RELEASE_HOST_TESTS)
  moodcam_test(composite_acceptance_test
    SOURCES firmware/composite_acceptance_test.cpp
    LIBS moodcam_firmware moodcam_test_support ${OpenCV_LIBS}
    LABEL host
    TIMEOUT 600)
  target_include_directories(composite_acceptance_test PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(composite_acceptance_test PRIVATE MOODCAM_DEMO_CLIP="${MOODCAM_DEMO_CLIP}")
  add_dependencies(composite_acceptance_test moodcam)
  if(TARGET moodcam-demo-input)
    add_dependencies(composite_acceptance_test moodcam-demo-input)
  endif()
endif()

if(MOODCAM_RELEASE_HOST_TESTS)
  if(TARGET moodcam-demo-clip)
    moodcam_test(demo_clip_test
      SOURCES tools/demo_clip_test.cpp
      LIBS moodcam_test_support ${OpenCV_LIBS} opencv_video
      LABEL host
      TIMEOUT 300)
    target_include_directories(demo_clip_test PRIVATE ${OpenCV_INCLUDE_DIRS})
    add_dependencies(demo_clip_test moodcam-demo-clip)
  endif()
endif()

moodcam_test(moodcam_cli_test
  SOURCES firmware/moodcam_cli_test.cpp
  LIBS moodcam_test_support ${OpenCV_LIBS}
  LABEL qemu
  TIMEOUT 300
  ENV "${MOODCAM_CHILD_ENV}")
target_include_directories(moodcam_cli_test PRIVATE ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(moodcam_cli_test PRIVATE MOODCAM_DEMO_CLIP="${MOODCAM_DEMO_CLIP}")
add_dependencies(moodcam_cli_test moodcam moodcam-health)
if(TARGET moodcam-demo-input)
  add_dependencies(moodcam_cli_test moodcam-demo-input)
endif()

# Two minutes of the live pipeline (native Release only; `ctest -LE soak` leaves it out).
if(MOODCAM_RELEASE_HOST_TESTS)
  moodcam_test(soak_test
    SOURCES firmware/soak_test.cpp
    LIBS moodcam_test_support ${OpenCV_LIBS}
    LABEL soak
    TIMEOUT 300)
  target_include_directories(soak_test PRIVATE ${OpenCV_INCLUDE_DIRS})
  target_compile_definitions(soak_test PRIVATE MOODCAM_DEMO_CLIP="${MOODCAM_DEMO_CLIP}")
  add_dependencies(soak_test moodcam)
  if(TARGET moodcam-demo-input)
    add_dependencies(soak_test moodcam-demo-input)
  endif()
endif()

# Shipped systemd units parse cleanly (host tool, not an emulated binary).
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME systemd.verify_units
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/systemd/verify_units.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:moodcam>)
  set_tests_properties(systemd.verify_units PROPERTIES TIMEOUT 60 LABELS host SKIP_RETURN_CODE 77)
endif()

# The .deb of this build (the aarch64 one is checked by tools/test.sh: host tools, cross build).
# Not of a sanitizer build: nobody ships one.
if(NOT CMAKE_CROSSCOMPILING AND NOT MOODCAM_SANITIZE)
  add_test(NAME packaging.deb COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/packaging/check_deb.sh ${CMAKE_BINARY_DIR} amd64)
  set_tests_properties(packaging.deb PROPERTIES TIMEOUT 300 LABELS host SKIP_RETURN_CODE 77)
endif()

# House rules on the source tree itself (once: the Release build checks them).
if(NOT CMAKE_CROSSCOMPILING AND NOT MOODCAM_SANITIZE)
  add_test(NAME style.check_sources COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/style/check_sources.sh ${PROJECT_SOURCE_DIR})
  set_tests_properties(style.check_sources PROPERTIES TIMEOUT 120 LABELS host SKIP_RETURN_CODE 77)
endif()

# moodcam-bench runs and speaks JSON (a smoke test of the binary; numbers are not judged here).
if(MOODCAM_BUILD_BENCH AND NOT CMAKE_CROSSCOMPILING)
  add_test(NAME bench.json_smoke
    COMMAND bash -c "$<TARGET_FILE:moodcam-bench> --benchmark_filter='^convert/bgr_to_rgb/640/480$' --benchmark_min_time=0.01 --benchmark_format=json | grep -q '\"name\": \"convert/bgr_to_rgb/640/480\"'")
  set_tests_properties(bench.json_smoke PROPERTIES TIMEOUT 120 LABELS host)
endif()
