# core: pure C++ and Eigen. No platform include paths, so a stray device header fails to compile.
add_library(moodcam_core STATIC
  base/color_convert.cpp
  base/expression.cpp
  base/frame_pool.cpp
  base/image.cpp
  base/status.cpp
  pipeline/duration_series.cpp
  pipeline/pipeline.cpp
)
target_include_directories(moodcam_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(moodcam_core PUBLIC Eigen3::Eigen)
