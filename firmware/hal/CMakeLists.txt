# sw_hal: the box's hardware behind small interfaces, each with a real and a
# simulated backend. No science here.
add_library(sw_hal STATIC
  src/clock.cpp
)
target_include_directories(sw_hal PUBLIC include)
target_link_libraries(sw_hal PRIVATE sw_warnings)
