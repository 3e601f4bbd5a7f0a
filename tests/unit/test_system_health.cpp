// The board's health as the kernel's files say it, and nothing where they
// are missing or not numbers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "sw/hal/system_health.hpp"

namespace {
namespace fs = std::filesystem;

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  const fs::path p = dir / name;
  std::ofstream(p) << text;
  return p;
}

TEST(SystemHealth, ReadsTheThermalZoneAndTheFirmwaresThrottlingWord) {
  const fs::path dir = fs::temp_directory_path() / ("sw-health-" + std::to_string(std::random_device{}()));
  fs::create_directories(dir);
  const int milli = 30000 + static_cast<int>(std::random_device{}() % 50000);
  sw::hal::HealthSources from{write(dir, "temp", std::to_string(milli) + "\n").string(),
                              write(dir, "throttled", "50005\n").string()};
  sw::hal::SystemHealth h = sw::hal::read_system_health(from);
  ASSERT_TRUE(h.soc_temp_c && h.throttled);
  EXPECT_DOUBLE_EQ(*h.soc_temp_c, milli / 1000.0);
  EXPECT_EQ(*h.throttled, 0x50005u);  // under-voltage now and since boot, throttled since boot
  EXPECT_TRUE(h.clock_synchronised.has_value());  // adjtimex answers everywhere; its value is the machine's

  from = {write(dir, "temp2", "warm\n").string(), (dir / "absent").string()};
  h = sw::hal::read_system_health(from);
  EXPECT_FALSE(h.soc_temp_c);
  EXPECT_FALSE(h.throttled);
  fs::remove_all(dir);
}

}  // namespace
