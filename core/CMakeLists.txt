# core: pure C++ and Eigen. No platform include paths, so a stray device header fails to compile.
add_library(moodcam_core STATIC
  base/color_convert.cpp
  base/expression.cpp
  base/frame_pool.cpp
  base/image.cpp
  base/status.cpp
  camera/reconnect_policy.cpp
  composite/composite_stage.cpp
  composite/cpu_layers.cpp
  composite/face_layers.cpp
  face/cnn_face_detector.cpp
  face/face_crop.cpp
  face/face_stage.cpp
  face/face_tracker.cpp
  face/landmark_estimator.cpp
  fit/appearance.cpp
  fit/face_fitter.cpp
  fit/face_model.cpp
  fit/fit_stage.cpp
  fit/landmark_spread.cpp
  fit/posed_face.cpp
  input/button_actions.cpp
  input/button_press.cpp
  nn/face_detector_net.cpp
  nn/landmark_net.cpp
  nn/mlp.cpp
  nn/model_file.cpp
  nn/kernels/reference/reference_kernels.cpp
  nn/kernels/neon/neon_kernels.cpp
  nn/kernels/x86/avx2_kernels.cpp
  pipeline/duration_series.cpp
  pipeline/pipeline.cpp
  render/rasterizer.cpp
  transform/expression_mapper.cpp
  transform/temporal_transform.cpp
  transform/transform_stage.cpp
)
target_include_directories(moodcam_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(moodcam_core PUBLIC Eigen3::Eigen)

# The AVX2 kernels alone are built for AVX2; they are used only when the CPU reports it.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(nn/kernels/x86/avx2_kernels.cpp PROPERTIES COMPILE_OPTIONS "-mavx2" COMPILE_DEFINITIONS MOODCAM_NN_AVX2)
endif()
