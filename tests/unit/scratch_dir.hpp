#pragma once
// A fresh, empty directory for one test, named after the test and the process.
#include <unistd.h>

#include <filesystem>
#include <string>

namespace sw::test {

inline std::filesystem::path scratch_dir(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("sw-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace sw::test
