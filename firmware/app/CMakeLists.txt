# stereoweighd: wires core and hal; owns time, threads and state.
add_executable(stereoweighd
  src/main.cpp
  src/version_cmd.cpp
)
target_link_libraries(stereoweighd PRIVATE sw_core sw_hal sw_version CLI11::CLI11 sw_warnings)
install(TARGETS stereoweighd RUNTIME DESTINATION bin)
