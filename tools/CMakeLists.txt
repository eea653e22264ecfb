# Host-only programs: the model converter, the landmark CLI, benchmarks.

# Where the converted models live. A cross build cannot run the converter, and a sanitizer build
# would make the same files slowly, so both use the native build's models and demo clip
# (tools/test.sh builds native first); tests that need them skip when absent.
if(CMAKE_CROSSCOMPILING OR MOODCAM_SANITIZE)
  set(MOODCAM_MAKES_ASSETS OFF)
  set(MOODCAM_MODEL_DIR "${PROJECT_SOURCE_DIR}/build/native/models" CACHE PATH "Folder of converted models")
else()
  set(MOODCAM_MAKES_ASSETS ON)
  set(MOODCAM_MODEL_DIR "${CMAKE_BINARY_DIR}/models" CACHE PATH "Folder of converted models")
endif()
set(MOODCAM_ASSET_DIR "${PROJECT_SOURCE_DIR}/build/assets" CACHE PATH "Folder of fetched assets (tools/setup.sh)")
# The talking demo clip is made from the models, next to them (a cross build uses the native one's).
get_filename_component(MOODCAM_DEMO_DIR "${MOODCAM_MODEL_DIR}/../demo" ABSOLUTE)
set(MOODCAM_DEMO_DIR ${MOODCAM_DEMO_DIR} PARENT_SCOPE)
set(MOODCAM_DEMO_CLIP "${MOODCAM_DEMO_DIR}/astronaut-talking.mp4")
set(MOODCAM_DEMO_TRUTH "${MOODCAM_DEMO_DIR}/astronaut-talking.csv")
set(MOODCAM_DEMO_CLIP ${MOODCAM_DEMO_CLIP} PARENT_SCOPE)
set(MOODCAM_FACE_API_DIR "${MOODCAM_ASSET_DIR}/face-api")
set(MOODCAM_CALIBRATION_PHOTOS
  ${MOODCAM_ASSET_DIR}/astronaut.png
  ${MOODCAM_FACE_API_DIR}/demo/sample1.jpg ${MOODCAM_FACE_API_DIR}/demo/sample2.jpg ${MOODCAM_FACE_API_DIR}/demo/sample3.jpg
  ${MOODCAM_FACE_API_DIR}/demo/sample4.jpg ${MOODCAM_FACE_API_DIR}/demo/sample5.jpg ${MOODCAM_FACE_API_DIR}/demo/sample6.jpg)
set(MOODCAM_CALIBRATION_PHOTOS ${MOODCAM_CALIBRATION_PHOTOS} PARENT_SCOPE)
set(MOODCAM_DETECTOR "/usr/share/opencv4/lbpcascades/lbpcascade_frontalface_improved.xml" CACHE FILEPATH "LBP face cascade")
# The tools' default face detector: the CNN model the native build converts.
set(MOODCAM_FACE_DETECTOR "${MOODCAM_MODEL_DIR}/detector.mcm")

# OpenCV DNN form of the landmark network: the speed baseline and a cross-check of the float one.
add_library(moodcam_opencv_baseline STATIC bench/opencv_landmark_net.cpp)
target_link_libraries(moodcam_opencv_baseline PUBLIC moodcam_core ${OpenCV_LIBS})
target_include_directories(moodcam_opencv_baseline PUBLIC ${OpenCV_INCLUDE_DIRS})

# Synthetic faces with known truth (fitting tests, benchmarks, demo clips).
add_library(moodcam_synthetic_face STATIC synth/synthetic_face.cpp)
target_link_libraries(moodcam_synthetic_face PUBLIC moodcam_core)

# Expression-mapping training: the synthetic speech + emotion data, the CycleGAN trainer, a domain
# classifier that judges the mappings, and plots. Built only where something uses it (not by
# default: the sanitizer build has no user of it).
add_library(moodcam_train STATIC EXCLUDE_FROM_ALL train/expression_data.cpp train/cyclegan.cpp train/domain_classifier.cpp train/line_plot.cpp
            train/mapping_evaluation.cpp train/int8_rounding.cpp)
target_link_libraries(moodcam_train PUBLIC moodcam_core ${OpenCV_LIBS})
target_include_directories(moodcam_train PUBLIC ${OpenCV_INCLUDE_DIRS})

add_executable(moodcam-landmarks landmarks/moodcam_landmarks.cpp)
target_link_libraries(moodcam-landmarks PRIVATE moodcam_core moodcam_platform_vision ${OpenCV_LIBS})
target_include_directories(moodcam-landmarks PRIVATE ${OpenCV_INCLUDE_DIRS})
install(TARGETS moodcam-landmarks RUNTIME DESTINATION bin)
target_compile_definitions(moodcam-landmarks PRIVATE
  MOODCAM_DEFAULT_MODEL="${MOODCAM_MODEL_DIR}/landmarks.mcm" MOODCAM_DEFAULT_DETECTOR="${MOODCAM_FACE_DETECTOR}")

# moodcam-track: the 3D fit of a video or photo as CSV (and a mesh overlay).
add_executable(moodcam-track track/moodcam_track.cpp)
target_link_libraries(moodcam-track PRIVATE moodcam_core moodcam_platform_vision ${OpenCV_LIBS})
target_include_directories(moodcam-track PRIVATE ${OpenCV_INCLUDE_DIRS})
install(TARGETS moodcam-track RUNTIME DESTINATION bin)
target_compile_definitions(moodcam-track PRIVATE
  MOODCAM_DEFAULT_MODEL_DIR="${MOODCAM_MODEL_DIR}" MOODCAM_DEFAULT_DETECTOR="${MOODCAM_FACE_DETECTOR}")

# moodcam-health: the verdict over the journal or a log file (runs on the box, from its timer).
add_library(moodcam_health_check STATIC health/health_check.cpp)
target_include_directories(moodcam_health_check PUBLIC ${PROJECT_SOURCE_DIR})
add_executable(moodcam-health health/moodcam_health.cpp)
target_link_libraries(moodcam-health PRIVATE moodcam_health_check moodcam_firmware)
install(TARGETS moodcam-health RUNTIME DESTINATION bin)

# Host-only tools (the converters, the trainer, the demo clip maker) and the files they make: in
# the native Release build; the cross and sanitizer builds use its files.
if(MOODCAM_MAKES_ASSETS)
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(moodcam-convert-landmarks convert/convert_landmarks.cpp convert/face_api_import.cpp)
  target_link_libraries(moodcam-convert-landmarks PRIVATE moodcam_core moodcam_platform_vision nlohmann_json::nlohmann_json ${OpenCV_LIBS})
  target_include_directories(moodcam-convert-landmarks PRIVATE ${OpenCV_INCLUDE_DIRS})

  add_custom_command(
    OUTPUT ${MOODCAM_MODEL_DIR}/landmarks.mcm
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MOODCAM_MODEL_DIR}
    COMMAND moodcam-convert-landmarks
      --manifest ${MOODCAM_FACE_API_DIR}/face_landmark_68_model-weights_manifest.json
      --weights ${MOODCAM_FACE_API_DIR}/face_landmark_68_model.bin
      --detector ${MOODCAM_DETECTOR}
      --out ${MOODCAM_MODEL_DIR}/landmarks.mcm
      ${MOODCAM_CALIBRATION_PHOTOS}
    DEPENDS moodcam-convert-landmarks
      ${MOODCAM_FACE_API_DIR}/face_landmark_68_model-weights_manifest.json ${MOODCAM_FACE_API_DIR}/face_landmark_68_model.bin
      ${MOODCAM_CALIBRATION_PHOTOS}
    COMMENT "Converting the face-api landmark model"
    VERBATIM)

  # face-api's TinyFaceDetector → detector.mcm, calibrated on real faces (the demo photos and the
  # shared portraits).
  add_executable(moodcam-convert-face-detector convert/convert_face_detector.cpp convert/face_api_import.cpp)
  target_link_libraries(moodcam-convert-face-detector PRIVATE moodcam_core nlohmann_json::nlohmann_json ${OpenCV_LIBS})
  target_include_directories(moodcam-convert-face-detector PRIVATE ${OpenCV_INCLUDE_DIRS})
  set(MOODCAM_DETECTOR_CALIBRATION_PHOTOS
    ${MOODCAM_FACE_API_DIR}/demo/sample1.jpg ${MOODCAM_FACE_API_DIR}/demo/sample2.jpg ${MOODCAM_FACE_API_DIR}/demo/sample3.jpg
    ${MOODCAM_FACE_API_DIR}/demo/sample4.jpg ${MOODCAM_FACE_API_DIR}/demo/sample5.jpg ${MOODCAM_FACE_API_DIR}/demo/sample6.jpg
    ${PROJECT_SOURCE_DIR}/../shared/faces/obama.jpg ${PROJECT_SOURCE_DIR}/../shared/faces/biden.jpg)
  add_custom_command(
    OUTPUT ${MOODCAM_MODEL_DIR}/detector.mcm
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MOODCAM_MODEL_DIR}
    COMMAND moodcam-convert-face-detector
      --manifest ${MOODCAM_FACE_API_DIR}/tiny_face_detector_model-weights_manifest.json
      --weights ${MOODCAM_FACE_API_DIR}/tiny_face_detector_model.bin
      --out ${MOODCAM_MODEL_DIR}/detector.mcm
      ${MOODCAM_DETECTOR_CALIBRATION_PHOTOS}
    DEPENDS moodcam-convert-face-detector
      ${MOODCAM_FACE_API_DIR}/tiny_face_detector_model-weights_manifest.json ${MOODCAM_FACE_API_DIR}/tiny_face_detector_model.bin
      ${MOODCAM_DETECTOR_CALIBRATION_PHOTOS}
    COMMENT "Converting the face-api face detector model"
    VERBATIM)
  add_custom_target(moodcam-detector-model ALL DEPENDS ${MOODCAM_MODEL_DIR}/detector.mcm)

  # The 3D face model (ICT Face Model Light from ../shared/assets) → face_model.mcm.
  set(MOODCAM_FACE_MODEL_SOURCE "${PROJECT_SOURCE_DIR}/../shared/assets/ict-face-model-light" CACHE PATH "ICT Face Model folder")
  add_executable(moodcam-import-face convert/import_face_model.cpp)
  target_link_libraries(moodcam-import-face PRIVATE moodcam_core nlohmann_json::nlohmann_json)
  file(GLOB MOODCAM_FACE_MODEL_FILES CONFIGURE_DEPENDS ${MOODCAM_FACE_MODEL_SOURCE}/*.obj ${MOODCAM_FACE_MODEL_SOURCE}/*.json
       ${MOODCAM_FACE_MODEL_SOURCE}/expressions/*.obj ${MOODCAM_FACE_MODEL_SOURCE}/identities/*.obj)
  add_custom_command(
    OUTPUT ${MOODCAM_MODEL_DIR}/face_model.mcm
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MOODCAM_MODEL_DIR}
    COMMAND moodcam-import-face --model ${MOODCAM_FACE_MODEL_SOURCE} --out ${MOODCAM_MODEL_DIR}/face_model.mcm
    DEPENDS moodcam-import-face ${MOODCAM_FACE_MODEL_FILES}
    COMMENT "Importing the ICT face model"
    VERBATIM)
  # moodcam-train: the expression mappings (the shipped models/expression_maps.mcm comes from it,
  # see the README for the command).
  add_executable(moodcam-train train/moodcam_train.cpp)
  target_link_libraries(moodcam-train PRIVATE moodcam_train)
  add_executable(moodcam-mapping-report train/moodcam_mapping_report.cpp)
  target_link_libraries(moodcam-mapping-report PRIVATE moodcam_train)

  # The expression maps are trained offline (moodcam-train, see the README) and committed.
  add_custom_command(
    OUTPUT ${MOODCAM_MODEL_DIR}/expression_maps.mcm
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MOODCAM_MODEL_DIR}
    COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/models/expression_maps.mcm ${MOODCAM_MODEL_DIR}/expression_maps.mcm
    DEPENDS ${PROJECT_SOURCE_DIR}/models/expression_maps.mcm
    COMMENT "Copying the trained expression maps"
    VERBATIM)
  add_custom_target(moodcam-models ALL DEPENDS ${MOODCAM_MODEL_DIR}/landmarks.mcm ${MOODCAM_MODEL_DIR}/face_model.mcm
                                               ${MOODCAM_MODEL_DIR}/expression_maps.mcm ${MOODCAM_MODEL_DIR}/detector.mcm)

  # moodcam-demo-clip: the demo photo made to talk (the compositor re-renders a speech sequence), with a truth CSV.
  add_executable(moodcam-demo-clip synth/moodcam_demo_clip.cpp)
  target_link_libraries(moodcam-demo-clip PRIVATE moodcam_train moodcam_platform_vision moodcam_core ${OpenCV_LIBS})
  target_include_directories(moodcam-demo-clip PRIVATE ${OpenCV_INCLUDE_DIRS})

  # moodcam-frame-faces: the real test photos' faces framed as calls (the upstream reference's input).
  add_executable(moodcam-frame-faces synth/moodcam_frame_faces.cpp)
  target_link_libraries(moodcam-frame-faces PRIVATE moodcam_core nlohmann_json::nlohmann_json ${OpenCV_LIBS})
  target_include_directories(moodcam-frame-faces PRIVATE ${OpenCV_INCLUDE_DIRS})

  # The demo input: the astronaut photo talking (fit, scripted speech, re-rendered), with its truth.
  add_custom_command(
    OUTPUT ${MOODCAM_DEMO_CLIP} ${MOODCAM_DEMO_TRUTH}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${MOODCAM_DEMO_DIR}
    COMMAND moodcam-demo-clip --photo ${MOODCAM_ASSET_DIR}/astronaut.png --model-dir ${MOODCAM_MODEL_DIR}
      --detector ${MOODCAM_DETECTOR} --out ${MOODCAM_DEMO_CLIP} --truth ${MOODCAM_DEMO_TRUTH} --frames 150 --seed 1
    DEPENDS moodcam-demo-clip ${MOODCAM_ASSET_DIR}/astronaut.png ${MOODCAM_MODEL_DIR}/landmarks.mcm ${MOODCAM_MODEL_DIR}/face_model.mcm
    COMMENT "Making the talking demo clip"
    VERBATIM)
  add_custom_target(moodcam-demo-input ALL DEPENDS ${MOODCAM_DEMO_CLIP})
endif()

if(MOODCAM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(moodcam-bench bench/moodcam_bench.cpp bench/convert_bench.cpp bench/io_bench.cpp bench/landmark_bench.cpp bench/fit_bench.cpp
                 bench/transform_bench.cpp bench/composite_bench.cpp
                 bench/detector_bench.cpp)
  target_link_libraries(moodcam-bench PRIVATE moodcam_firmware moodcam_platform_vision moodcam_opencv_baseline moodcam_synthetic_face moodcam_train
                        opencv_stitching benchmark::benchmark)
  target_compile_definitions(moodcam-bench PRIVATE MOODCAM_MODEL_DIR="${MOODCAM_MODEL_DIR}" MOODCAM_ASSET_DIR="${MOODCAM_ASSET_DIR}")
  target_compile_definitions(moodcam-bench PRIVATE MOODCAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
