# firmware: wiring, threads, CLI.
find_package(Threads REQUIRED)

add_library(moodcam_firmware STATIC
  app.cpp
  button_control.cpp
  config.cpp
  face_models.cpp
  fitted_source.cpp
  frame_loop.cpp
  options.cpp
  paced_source.cpp
  platform_factory.cpp
  resilient_source.cpp
  service_monitor.cpp
  stats_report.cpp
  thread_worker.cpp
  trace_writer.cpp
)
target_link_libraries(moodcam_firmware
  PUBLIC moodcam_core moodcam_platform_fake moodcam_platform_file moodcam_platform_system moodcam_platform_vision moodcam_platform_v4l2 Threads::Threads
  PRIVATE PkgConfig::TOMLPP)
if(TARGET moodcam_platform_drm)
  target_link_libraries(moodcam_firmware PUBLIC moodcam_platform_drm)
endif()
if(TARGET moodcam_platform_gles)
  target_link_libraries(moodcam_firmware PUBLIC moodcam_platform_gles)
endif()
if(TARGET moodcam_platform_libcamera)
  target_link_libraries(moodcam_firmware PUBLIC moodcam_platform_libcamera)
endif()
if(TARGET moodcam_platform_gpio)
  target_link_libraries(moodcam_firmware PUBLIC moodcam_platform_gpio)
endif()
if(TARGET moodcam_platform_systemd)
  target_link_libraries(moodcam_firmware PUBLIC moodcam_platform_systemd)
endif()

add_executable(moodcam main.cpp)
target_link_libraries(moodcam PRIVATE moodcam_firmware)
install(TARGETS moodcam RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/config/moodcam.toml DESTINATION /etc/moodcam)
