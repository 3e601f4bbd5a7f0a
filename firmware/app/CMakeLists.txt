# stereoweighd: wires core and hal; owns time, threads and state.
# Everything but main() is a library, so tests can use the same pieces.
find_package(Threads REQUIRED)
add_library(sw_app STATIC
  src/disparity_cmd.cpp
  src/measure_cmd.cpp
  src/thread_pool.cpp
  src/version_cmd.cpp
)
target_include_directories(sw_app PUBLIC src)
target_link_libraries(sw_app PUBLIC sw_core sw_hal sw_version CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads PRIVATE sw_warnings)

add_executable(stereoweighd src/main.cpp)
target_link_libraries(stereoweighd PRIVATE sw_app sw_warnings)
install(TARGETS stereoweighd RUNTIME DESTINATION bin)
