include(GNUInstallDirs)
# stereoweighd: wires core and hal; owns time, threads and state.
# Everything but main() is a library, so tests can use the same pieces.
find_package(Threads REQUIRED)
# The register map's C++ table and the run configuration's declaration,
# generated from their one declarations.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(SW_MODBUS_MAP_HPP ${CMAKE_BINARY_DIR}/generated/modbus_map.hpp)
add_custom_command(OUTPUT ${SW_MODBUS_MAP_HPP}
  COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/tools/gen/modbus_map.py cpp ${SW_MODBUS_MAP_HPP}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/modbus/register_map.json ${CMAKE_SOURCE_DIR}/tools/gen/modbus_map.py
  COMMENT "modbus_map.hpp from register_map.json")
set(SW_RUN_CONFIG_HPP ${CMAKE_BINARY_DIR}/generated/run_config_decl.hpp)
add_custom_command(OUTPUT ${SW_RUN_CONFIG_HPP}
  COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/tools/gen/service_decl.py config cpp ${SW_RUN_CONFIG_HPP}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/declarations/run_config.json ${CMAKE_SOURCE_DIR}/tools/gen/service_decl.py
  COMMENT "run_config_decl.hpp from run_config.json")
# Its own target: a custom command among sw_app's sources would make every
# sw_app object wait until sw_core and sw_hal are built and archived (CMake
# orders a target's custom commands after its dependencies), which left one
# of the two cores idle for about two minutes of each build.
add_custom_target(sw_app_generated DEPENDS ${SW_MODBUS_MAP_HPP} ${SW_RUN_CONFIG_HPP})

# The rooms of the appliance (docs/architecture.md): cli/ the commands,
# appliance/ the loop and what it owns, modbus/ the Modbus server,
# service_port/ the service port and the settings it keeps.
add_library(sw_app STATIC
  src/appliance/appliance.cpp
  src/appliance/appliance_cycle.cpp
  src/appliance/appliance_hooks.cpp
  src/appliance/appliance_zero.cpp
  src/appliance/appliance_modbus.cpp
  src/appliance/capture.cpp
  src/appliance/logging.cpp
  src/appliance/measurer.cpp
  src/appliance/params_apply.cpp
  src/appliance/run_config.cpp
  src/appliance/stored_tare.cpp
  src/appliance/thread_pool.cpp
  src/appliance/watchdog.cpp
  src/cli/disparity_cmd.cpp
  src/cli/measure_cmd.cpp
  src/cli/params_cmd.cpp
  src/cli/png_out.cpp
  src/cli/run_cmd.cpp
  src/cli/version_cmd.cpp
  src/modbus/modbus_request.cpp
  src/modbus/modbus_server.cpp
  src/service_port/pictures.cpp
  src/service_port/service_handlers.cpp
  src/service_port/service_server.cpp
  src/service_port/settings_keeper.cpp
  src/service_port/settings_keeper_refusals.cpp
  src/service_port/settings_keeper_tare.cpp
  src/service_port/settings_keeper_trail.cpp
)
target_include_directories(sw_app PUBLIC src ${CMAKE_BINARY_DIR}/generated)
target_compile_definitions(sw_app PUBLIC SW_SEALED_REPLAY=$<BOOL:${SW_SEALED_REPLAY}>)
add_dependencies(sw_app sw_app_generated)
target_link_libraries(sw_app PUBLIC sw_core sw_hal sw_service sw_version CLI11::CLI11 nlohmann_json::nlohmann_json
  PkgConfig::MODBUS PkgConfig::SYSTEMD spdlog::spdlog Threads::Threads PRIVATE sw_warnings sw_cold)

add_executable(stereoweighd src/main.cpp)
target_link_libraries(stereoweighd PRIVATE sw_app sw_warnings sw_cold)
install(TARGETS stereoweighd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
