# The .deb: `cmake --build --preset box --target package` in the Debian 13
# root (arm64, the box's; tools/trixie) or `--preset host` (amd64, Debian 12).
# Contents are checked by tests/e2e/test_package.py, the installed package
# by tools/box-install-check.
include(GNUInstallDirs)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/stereoweighd.service DESTINATION lib/systemd/system)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/stereoweighd.conf DESTINATION /etc/stereoweigh)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/60-stereoweigh.rules DESTINATION lib/udev/rules.d)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/stereoweigh-imx296.conf DESTINATION lib/modprobe.d)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/stereoweigh.sysusers DESTINATION lib/sysusers.d RENAME stereoweigh.conf)
install(FILES ${CMAKE_SOURCE_DIR}/packaging/libcamera-pisp.yaml ${CMAKE_SOURCE_DIR}/packaging/libcamera-vc4.yaml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/stereoweigh)
install(FILES ${CMAKE_SOURCE_DIR}/README.md ${CMAKE_SOURCE_DIR}/docs/modbus.md ${CMAKE_SOURCE_DIR}/docs/volume.md
              ${CMAKE_SOURCE_DIR}/docs/disparity.md ${CMAKE_SOURCE_DIR}/docs/service.md ${CMAKE_SOURCE_DIR}/docs/params.md
              ${CMAKE_SOURCE_DIR}/docs/protocol.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES ${CMAKE_SOURCE_DIR}/hw/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME hardware.md)
install(FILES ${CMAKE_SOURCE_DIR}/hw/stereoweigh-overlay.dts DESTINATION ${CMAKE_INSTALL_DATADIR}/stereoweigh)

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME stereoweigh)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "stereoweigh maintainers <maintainers@stereoweigh.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "stereo-vision weigher: volume and mass over Modbus")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64")
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE arm64)
else()
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE amd64)
endif()
# The libraries' packages from dpkg-shlibdeps, in the distribution the
# package is built in (the box's: Debian 13, whose arm64 libraries the root
# holds); systemd for systemd-sysusers in postinst.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA "${CMAKE_SOURCE_DIR}/packaging/conffiles;${CMAKE_SOURCE_DIR}/packaging/postinst")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
include(CPack)
