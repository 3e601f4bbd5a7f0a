# Version facts baked into the binary. The git hash is re-read at every build
# (not only at configure), so `--version` never names a stale commit.
set(SW_VERSION_IN  ${CMAKE_SOURCE_DIR}/cmake/version.hpp.in)
set(SW_VERSION_OUT ${CMAKE_BINARY_DIR}/generated/sw/version.hpp)
add_custom_target(sw_version_header
  COMMAND ${CMAKE_COMMAND}
          -DIN=${SW_VERSION_IN} -DOUT=${SW_VERSION_OUT} -DSRC=${CMAKE_SOURCE_DIR}
          -DVERSION=${PROJECT_VERSION} -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
          -P ${CMAKE_SOURCE_DIR}/cmake/WriteVersion.cmake
  BYPRODUCTS ${SW_VERSION_OUT}
  COMMENT "version header")
add_library(sw_version INTERFACE)
add_dependencies(sw_version sw_version_header)
target_include_directories(sw_version INTERFACE ${CMAKE_BINARY_DIR}/generated)
