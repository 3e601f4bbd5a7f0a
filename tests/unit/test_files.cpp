// The data directory's file helpers: a durable replacement leaves the new
// bytes and no temporary; a failed one leaves the old file as it was.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "sw/service/error.hpp"
#include "sw/service/files.hpp"

namespace fs = std::filesystem;
using namespace sw::service;

namespace {

fs::path fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("sw-files-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Files, DurableWriteReplacesTheFileAndLeavesNoTemporary) {
  const fs::path d = fresh("replace");
  const std::string p = (d / "tare").string();
  durable_write(p, "old bytes");
  durable_write(p, std::string("new\0bytes", 9));
  EXPECT_EQ(read_file(p).value(), std::string("new\0bytes", 9));
  EXPECT_FALSE(fs::exists(p + ".new"));
  EXPECT_FALSE(read_file((d / "absent").string()).has_value());
  fs::remove_all(d);
}

TEST(Files, AFailedDurableWriteLeavesTheOldFile) {
  const fs::path d = fresh("fail");
  const std::string p = (d / "sealed").string();
  durable_write(p, "sealed\n");
  fs::create_directory(p + ".new");  // the temporary cannot be created
  try {
    durable_write(p, "unsealed\n");
    FAIL() << "no error";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.code(), Err::k_store_failed);
    EXPECT_NE(std::string(e.what()).find("cannot create"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(p).value(), "sealed\n");
  fs::remove_all(d);
}

}  // namespace
