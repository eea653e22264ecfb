# platform: interfaces (api/), fakes (fake/), file I/O (file/), system services (system/), vision (OpenCV).
add_library(moodcam_platform_fake STATIC
  fake/fake_camera.cpp
  fake/recording_sink.cpp
)
target_link_libraries(moodcam_platform_fake PUBLIC moodcam_core)

add_library(moodcam_platform_system STATIC
  system/steady_clock.cpp
)
target_link_libraries(moodcam_platform_system PUBLIC moodcam_core)

add_library(moodcam_platform_file STATIC
  file/file_names.cpp
  file/file_sinks.cpp
  file/file_sources.cpp
)
target_link_libraries(moodcam_platform_file PUBLIC moodcam_core PRIVATE ${OpenCV_LIBS})
target_include_directories(moodcam_platform_file PRIVATE ${OpenCV_INCLUDE_DIRS})

add_library(moodcam_platform_vision STATIC
  vision/cascade_face_detector.cpp
)
target_link_libraries(moodcam_platform_vision PUBLIC moodcam_core PRIVATE ${OpenCV_LIBS})
target_include_directories(moodcam_platform_vision PRIVATE ${OpenCV_INCLUDE_DIRS})
