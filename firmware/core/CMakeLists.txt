# sw_core: the measuring science. No hardware, no threads of its own, no
# header of hal or app. Everything here can be fed from files in a test.
add_library(sw_core STATIC
  src/geometry/calibration.cpp
  src/geometry/rectification.cpp
  src/image/pfm.cpp
  src/measure/materials.cpp
  src/measure/plane_fit.cpp
  src/measure/survey.cpp
  src/measure/volume.cpp
  src/measure/volume_stages.cpp
  src/measure/measurable.cpp
  src/measure/zero_change.cpp
  src/measure/exposure.cpp
  src/measure/sharpness.cpp
  src/image/png_io.cpp
  src/simd/targets.cpp
  src/stereo/census.cpp
  src/stereo/census_scalar.cpp
  src/stereo/kernels.cpp
  src/stereo/kernels_scalar.cpp
  src/stereo/matcher.cpp
  src/stereo/byte_sweep.cpp
  src/stereo/postprocess.cpp
  src/stereo/recover.cpp
  src/stereo/refine.cpp
  src/stereo/pyramid_rows.cpp
  src/stereo/refine_rows.cpp
  src/stereo/row_scan.cpp
  src/stereo/sgm.cpp
  src/stereo/slot_sweep.cpp
  src/stereo/slot_sweep_coarse.cpp
  src/stereo/windows.cpp
  src/stereo/windows_rows.cpp
)
target_include_directories(sw_core
  PUBLIC include
  PRIVATE src)   # HWY_TARGET_INCLUDE paths are relative to src/
target_link_libraries(sw_core
  PUBLIC opencv_core opencv_imgproc Eigen3::Eigen
  PRIVATE PkgConfig::HWY PNG::PNG sw_warnings)
# Every attainable target but the superseded, the scalar baseline included, so the tests
# can hold each compiled kernel against its scalar twin on every path a CPU
# might take. AVX3_DL (Ice Lake and later: native 16/32-bit popcount for the
# census cost) is opt-in in Highway 1.0.3. Not compiled, each target costing
# about a sixth of the build's time in the sweep files: SSSE3, SSE4 and AVX3 on x86
# (the box is aarch64; an x86 host without AVX3_DL runs AVX2, one without
# AVX2 the scalar baseline), and on aarch64 every SVE target (SVE, SVE2 and
# their fixed-length forms): the box's Cortex-A76 (and the A72 before it)
# has none, the ARM servers that have one run NEON as well, and the two
# that were compiled took half of the aarch64 build's time in the sweep
# files. Highway 1.1 and later add NEON_BF16 (Armv8.6 bf16 and dot
# products): neither Cortex-A76 nor A72 has them, so it is not compiled
# either, and the box's NEON path is the only aarch64 one.
set(sw_hwy_disabled "HWY_SSSE3|HWY_SSE4|HWY_AVX3|HWY_SVE|HWY_SVE2|HWY_SVE_256|HWY_SVE2_128")
if(HWY_VERSION VERSION_GREATER_EQUAL 1.1)
  string(APPEND sw_hwy_disabled "|HWY_NEON_BF16")
endif()
target_compile_definitions(sw_core PRIVATE HWY_COMPILE_ALL_ATTAINABLE HWY_WANT_AVX3_DL
  "HWY_DISABLED_TARGETS=(${sw_hwy_disabled})")
# The slot sweep in two files, so that the two cores of a build share it
# (at -O3 in one file it was the longest step of the build on both
# architectures: 162 s of CPU on x86-64 for five targets). Its widths 8 and
# 16 at -O2 (48 s against 76 s): with the default settings the finer levels
# take the byte sweep, and only 4 paths or --wide-paths run them. Widths 32
# and 48 (a coarsest level, run every match) keep -O3: at -O2 the coarsest
# level of the 1.6 MP pair took 3.4-6.1 ms against 1.8-2.9 ms.
# Release only: a Debug build (the sanitizers') keeps -O0, since -O2 with
# ASan took that file over ten minutes to compile.
set_source_files_properties(src/stereo/slot_sweep.cpp PROPERTIES COMPILE_OPTIONS $<$<CONFIG:Release>:-O2>)
