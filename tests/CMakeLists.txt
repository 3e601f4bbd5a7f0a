include(GoogleTest)

# C++ unit tests: one binary, every case registered with ctest (label unit).
add_executable(sw_unit_tests
  unit/test_census.cpp
  unit/test_kernels.cpp
  unit/test_matcher.cpp
  unit/test_pyramid_rows.cpp
  unit/test_refine.cpp
  unit/test_windows_rows.cpp
  unit/test_fill_holes.cpp
  unit/test_thread_pool.cpp
  unit/test_files.cpp
  unit/test_measure.cpp
  unit/test_volume_stages.cpp
  unit/test_zero_change.cpp
  unit/test_exposure.cpp
  unit/test_sharpness.cpp
  unit/test_system_health.cpp
  unit/test_pfm_png.cpp
  unit/test_plane.cpp
  unit/test_plane_fit.cpp
  unit/test_serial_port.cpp
  unit/test_simd_target.cpp
  unit/test_capture.cpp
  unit/test_clock.cpp
  unit/test_event_log.cpp
  unit/test_frame.cpp
  unit/test_param_store.cpp
  unit/test_schema.cpp
  unit/test_protocol_vectors.cpp
  unit/test_modbus_request.cpp
)
target_link_libraries(sw_unit_tests PRIVATE sw_core sw_hal sw_app GTest::gtest GTest::gtest_main sw_warnings sw_cold)
target_compile_definitions(sw_unit_tests PRIVATE SW_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
# PRE_TEST: list the cases when ctest runs (under qemu for aarch64), not at
# build time, so building never needs the emulator.
gtest_discover_tests(sw_unit_tests DISCOVERY_MODE PRE_TEST PROPERTIES LABELS unit)

# The binary reports its architecture and the SIMD target picked at run time.
# Under qemu-aarch64 -cpu cortex-a76 that must be NEON: the path the box runs.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64")
  set(sw_expect_arch "arch: aarch64\nsimd: NEON\n")
else()
  set(sw_expect_arch "arch: x86_64\nsimd: (AVX3_DL|AVX2|SCALAR)\n")
endif()
add_test(NAME version_reports_arch_and_simd COMMAND stereoweighd --version)
set_tests_properties(version_reports_arch_and_simd PROPERTIES
  PASS_REGULAR_EXPRESSION "${sw_expect_arch}" LABELS "unit;cli")

# qemu's default "max" CPU has SVE2, which no target of the build uses
# (firmware/core/CMakeLists.txt): the dispatcher must pick NEON there too.
if(CMAKE_CROSSCOMPILING AND CMAKE_SYSTEM_PROCESSOR MATCHES "aarch64")
  add_test(NAME simd_target_on_qemu_max_cpu
           COMMAND qemu-aarch64 -cpu max $<TARGET_FILE:sw_unit_tests> --gtest_filter=SimdTarget.*)
  set_tests_properties(simd_target_on_qemu_max_cpu PROPERTIES LABELS unit)
endif()

# The virtual-camera test's stand-in for /dev/udmabuf (tests/box/udmabuf_shim.c):
# libcamera 0.4's virtual cameras need a dma-buf provider, which the test
# machines' kernel lacks. Built where that libcamera is (the box's build).
if(LIBCAMERA_FOUND AND LIBCAMERA_VERSION VERSION_GREATER_EQUAL 0.4)
  add_library(sw_udmabuf_shim SHARED box/udmabuf_shim.c)
  target_link_libraries(sw_udmabuf_shim PRIVATE ${CMAKE_DL_LIBS})
endif()
