# Finds OpenCV core + imgproc without OpenCV's own CMake config.
#
# Debian 12 ships OpenCVConfig.cmake only in the amd64 umbrella package
# libopencv-dev, which cannot be installed for arm64 (its calib3d/imgcodecs
# dependencies conflict). libopencv-{core,imgproc}-dev:arm64 do install; this
# module finds their headers and libraries the multiarch way
# (CMAKE_LIBRARY_ARCHITECTURE picks /usr/lib/<triplet> and
# /usr/include/<triplet>) and creates the imported targets opencv_core and
# opencv_imgproc with the same names OpenCV's config uses.
include(FindPackageHandleStandardArgs)
find_path(OpenCVModules_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
# cvconfig.h is per architecture (multiarch include dir).
find_path(OpenCVModules_ARCH_INCLUDE_DIR opencv2/cvconfig.h PATH_SUFFIXES opencv4)
find_library(OpenCVModules_core_LIBRARY opencv_core)
find_library(OpenCVModules_imgproc_LIBRARY opencv_imgproc)
find_package_handle_standard_args(OpenCVModules REQUIRED_VARS
  OpenCVModules_INCLUDE_DIR OpenCVModules_ARCH_INCLUDE_DIR
  OpenCVModules_core_LIBRARY OpenCVModules_imgproc_LIBRARY)
if(OpenCVModules_FOUND)
  foreach(m core imgproc)
    if(NOT TARGET opencv_${m})
      add_library(opencv_${m} UNKNOWN IMPORTED)
      set_target_properties(opencv_${m} PROPERTIES
        IMPORTED_LOCATION "${OpenCVModules_${m}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${OpenCVModules_INCLUDE_DIR};${OpenCVModules_ARCH_INCLUDE_DIR}")
    endif()
  endforeach()
  set_property(TARGET opencv_imgproc APPEND PROPERTY INTERFACE_LINK_LIBRARIES opencv_core)
  set(OpenCV_VERSION "(core+imgproc, no config)")
endif()
