# Install layout (FHS, prefix /usr) and the Debian package: `cpack -G DEB` in a build folder.
include(GNUInstallDirs)

install(FILES ${PROJECT_SOURCE_DIR}/systemd/moodcam.service ${PROJECT_SOURCE_DIR}/systemd/moodcam-health.service
              ${PROJECT_SOURCE_DIR}/systemd/moodcam-health.timer
        DESTINATION lib/systemd/system)
install(FILES ${PROJECT_SOURCE_DIR}/config/udev/99-moodcam.rules DESTINATION lib/udev/rules.d OPTIONAL)
install(FILES ${PROJECT_SOURCE_DIR}/config/modprobe.d/moodcam-v4l2loopback.conf DESTINATION lib/modprobe.d OPTIONAL)
install(FILES ${PROJECT_SOURCE_DIR}/config/modules-load.d/moodcam.conf DESTINATION lib/modules-load.d OPTIONAL)
install(FILES ${PROJECT_SOURCE_DIR}/README.md ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION share/doc/moodcam)
# The model file is the same for every CPU; a cross build takes the native build's.
install(FILES ${MOODCAM_MODEL_DIR}/landmarks.mcm ${MOODCAM_MODEL_DIR}/face_model.mcm ${MOODCAM_MODEL_DIR}/expression_maps.mcm
              ${MOODCAM_MODEL_DIR}/detector.mcm
        DESTINATION share/moodcam/models)
# The face model is derived from ICT-FaceKit (MIT): its licence travels with it.
install(FILES ${PROJECT_SOURCE_DIR}/../shared/assets/ict-face-model-light/LICENSE DESTINATION share/moodcam/models
        RENAME face_model.mcm.LICENSE)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME moodcam)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "moodcam maintainers <moodcam@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Expression-transforming camera for video calls")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION video)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64|arm64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
else()
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
endif()
# Named, not computed: dpkg-shlibdeps cannot read a cross sysroot.
set(CPACK_DEBIAN_PACKAGE_DEPENDS
  "libc6 (>= 2.36), libstdc++6 (>= 12), libopencv-core406, libopencv-imgproc406, libopencv-imgcodecs406, libopencv-videoio406, libopencv-objdetect406, libopencv-dnn406, opencv-data, libsystemd0, libgpiod2, libcamera0.0.3, libdrm2, libegl1, libgbm1, libgles2, libtomlplusplus3, adduser")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "v4l2loopback-dkms")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  ${PROJECT_SOURCE_DIR}/packaging/conffiles ${PROJECT_SOURCE_DIR}/packaging/postinst ${PROJECT_SOURCE_DIR}/packaging/prerm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
