// The data directory's file helpers: a durable replacement leaves the new
// bytes and no temporary; a failed one leaves the old file as it was.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "sw/service/error.hpp"
#include "sw/service/files.hpp"
#include "scratch_dir.hpp"

namespace fs = std::filesystem;
using namespace sw::service;

namespace {

TEST(Files, DurableWriteReplacesTheFileAndLeavesNoTemporary) {
  const fs::path d = sw::test::scratch_dir("files-replace");
  const std::string p = (d / "tare").string();
  durable_write(p, "old bytes");
  durable_write(p, std::string("new\0bytes", 9));
  EXPECT_EQ(read_file(p).value(), std::string("new\0bytes", 9));
  EXPECT_FALSE(fs::exists(p + ".new"));
  EXPECT_FALSE(read_file((d / "absent").string()).has_value());
  fs::remove_all(d);
}

TEST(Files, AFailedDurableWriteLeavesTheOldFile) {
  const fs::path d = sw::test::scratch_dir("files-fail");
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
