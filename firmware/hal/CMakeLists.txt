# sw_hal: the box's hardware behind small interfaces, each with a real and a
# simulated backend. No science here. Real backends are built whenever
# their library is found.
add_library(sw_hal STATIC
  src/clock.cpp
  src/lines.cpp
  src/replay_camera.cpp
  src/serial_port.cpp
  src/system_health.cpp
)
target_include_directories(sw_hal PUBLIC include)
target_link_libraries(sw_hal PUBLIC sw_core PRIVATE nlohmann_json::nlohmann_json sw_warnings)
if(LIBCAMERA_FOUND)
  target_sources(sw_hal PRIVATE src/libcamera_camera.cpp)
  target_compile_definitions(sw_hal PRIVATE SW_HAVE_LIBCAMERA=1)
  target_link_libraries(sw_hal PRIVATE PkgConfig::LIBCAMERA)
endif()
if(GPIOD_FOUND)
  # libgpiod's API changed with 2.0 (Debian 12 ships 1.6, Debian 13 2.2)
  target_sources(sw_hal PRIVATE src/gpiod_lines.cpp)
  if(GPIOD_VERSION VERSION_LESS 2)
    target_sources(sw_hal PRIVATE src/gpiod_lines_v1.cpp)
  else()
    target_sources(sw_hal PRIVATE src/gpiod_lines_v2.cpp)
  endif()
  target_compile_definitions(sw_hal PRIVATE SW_HAVE_GPIOD=1)
  target_link_libraries(sw_hal PRIVATE PkgConfig::GPIOD)
endif()
