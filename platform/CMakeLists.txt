# platform: interfaces (api/), fakes (fake/), file I/O (file/), system services (system/), vision (OpenCV).
add_library(moodcam_platform_fake STATIC
  fake/fake_camera.cpp
  fake/recording_sink.cpp
)
target_link_libraries(moodcam_platform_fake PUBLIC moodcam_core)

find_package(Threads REQUIRED)
add_library(moodcam_platform_system STATIC
  system/errno_text.cpp
  system/health_text.cpp
  system/stderr_filter.cpp
  system/steady_clock.cpp
)
target_link_libraries(moodcam_platform_system PUBLIC moodcam_core Threads::Threads)

add_library(moodcam_platform_file STATIC
  file/file_names.cpp
  file/file_sinks.cpp
  file/output_file.cpp
  file/file_identity.cpp
  file/image_header.cpp
  file/file_sources.cpp
  file/frame_fitter.cpp
)
target_link_libraries(moodcam_platform_file PUBLIC moodcam_core moodcam_platform_system PRIVATE ${OpenCV_LIBS})
target_include_directories(moodcam_platform_file PRIVATE ${OpenCV_INCLUDE_DIRS})

add_library(moodcam_platform_vision STATIC
  vision/cascade_face_detector.cpp
  vision/cpu_compositor.cpp
  vision/face_detectors.cpp
  vision/status_card.cpp
)
target_link_libraries(moodcam_platform_vision PUBLIC moodcam_core PRIVATE ${OpenCV_LIBS})
target_include_directories(moodcam_platform_vision PRIVATE ${OpenCV_INCLUDE_DIRS})

# systemd: sd_notify and the journal (MOODCAM_WITH_SYSTEMD).
if(MOODCAM_HAVE_SYSTEMD)
  add_library(moodcam_platform_systemd STATIC
    systemd/journal_health_log.cpp
    systemd/sd_notifier.cpp
  )
  target_link_libraries(moodcam_platform_systemd PUBLIC moodcam_platform_system PkgConfig::MOODCAM_SYSTEMD)
  target_compile_definitions(moodcam_platform_systemd PUBLIC MOODCAM_HAVE_SYSTEMD=1)
endif()

# V4L2 (kernel headers; OpenCV for MJPEG): USB webcam capture and the loopback output, through an
# injectable syscall layer.
add_library(moodcam_platform_v4l2 STATIC
  v4l2/v4l2_camera_source.cpp
  v4l2/v4l2_io.cpp
  v4l2/v4l2_output_sink.cpp
)
target_link_libraries(moodcam_platform_v4l2 PUBLIC moodcam_core moodcam_platform_system PRIVATE ${OpenCV_LIBS})
target_include_directories(moodcam_platform_v4l2 PRIVATE ${OpenCV_INCLUDE_DIRS})

# GPIO buttons through libgpiod 1.6 (MOODCAM_WITH_GPIOD).
if(MOODCAM_HAVE_GPIOD)
  add_library(moodcam_platform_gpio STATIC gpio/gpiod_buttons.cpp)
  target_link_libraries(moodcam_platform_gpio PUBLIC moodcam_core PkgConfig::MOODCAM_GPIOD)
  target_compile_definitions(moodcam_platform_gpio PUBLIC MOODCAM_HAVE_GPIOD=1)
endif()

# The Pi camera through libcamera 0.0.3 (MOODCAM_WITH_LIBCAMERA).
if(MOODCAM_HAVE_LIBCAMERA)
  add_library(moodcam_platform_libcamera STATIC libcamera/libcamera_source.cpp)
  target_link_libraries(moodcam_platform_libcamera PUBLIC moodcam_core PkgConfig::MOODCAM_LIBCAMERA)
  target_compile_definitions(moodcam_platform_libcamera PUBLIC MOODCAM_HAVE_LIBCAMERA=1)
endif()

# HDMI through DRM/KMS dumb buffers and page flips (MOODCAM_WITH_DRM), over an injectable libdrm layer.
if(MOODCAM_HAVE_DRM)
  add_library(moodcam_platform_drm STATIC drm/drm_api.cpp drm/drm_sink.cpp)
  target_link_libraries(moodcam_platform_drm PUBLIC moodcam_core moodcam_platform_system PkgConfig::MOODCAM_DRM)
  target_compile_definitions(moodcam_platform_drm PUBLIC MOODCAM_HAVE_DRM=1)
  # The GPU path (hdmi-gl): GLES into GBM buffers of the display's card.
  if(MOODCAM_HAVE_GLES)
    target_sources(moodcam_platform_drm PRIVATE drm/gl_scanout.cpp)
    target_link_libraries(moodcam_platform_drm PRIVATE moodcam_platform_gles PkgConfig::MOODCAM_GLES)
    target_compile_definitions(moodcam_platform_drm PUBLIC MOODCAM_HAVE_GL_SCANOUT=1)
  endif()
endif()

# The compositor on OpenGL ES 3 through a headless EGL context: GBM on the box, Mesa's surfaceless
# platform elsewhere (MOODCAM_WITH_GLES).
if(MOODCAM_HAVE_GLES)
  add_library(moodcam_platform_gles STATIC egl/egl_context.cpp gles/gl_program.cpp gles/gles_compositor.cpp)
  target_link_libraries(moodcam_platform_gles PUBLIC moodcam_core moodcam_platform_system PkgConfig::MOODCAM_GLES)
  target_compile_definitions(moodcam_platform_gles PUBLIC MOODCAM_HAVE_GLES=1)
endif()
