// The event log: a chain that shows an edited or removed entry, and a torn
// last line after a power cut.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "sw/service/event_log.hpp"
#include "sw/service/files.hpp"

namespace fs = std::filesystem;
using namespace sw::service;

namespace {
std::string slurp(const fs::path& p) { return read_file(p.string()).value_or(""); }
fs::path fresh(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("sw-log-" + name + "-" + std::to_string(::getpid()) + ".log");
  fs::remove(p);
  return p;
}
std::string five_entries(const fs::path& p) {
  EventLog log(p.string());
  log.open();
  for (int i = 0; i < 5; ++i)
    log.append({"param_commit", "service", "set-" + std::to_string(i), "set-" + std::to_string(i + 1), "test", i % 2 == 0});
  return slurp(p);
}
}  // namespace

TEST(EventLog, AnIntactChainCountsItsMetrologicalEntries) {
  const fs::path p = fresh("ok");
  const std::string text = five_entries(p);
  const LogCheck c = check_log(text);
  EXPECT_TRUE(c.ok) << c.problem;
  EXPECT_EQ(c.entries, 5u);
  EXPECT_EQ(c.audit_counter, 3u);
  EventLog again(p.string());
  EXPECT_TRUE(again.open().ok);
  EXPECT_EQ(again.append({"seal", "service", "", "", "", true}), 6u);
  EXPECT_EQ(again.audit_counter(), 4u);
  fs::remove(p);
}

TEST(EventLog, AnEditedEntryInTheMiddleIsFoundWithItsSequenceNumber) {
  const fs::path p = fresh("edit");
  std::string text = five_entries(p);
  const auto at = text.find("set-2\",\"old_id\"") != std::string::npos ? text.find("set-2\",\"old_id\"") : text.find("\"new_id\":\"set-3\"");
  ASSERT_NE(at, std::string::npos);
  std::string edited = text;
  edited[text.find("set-3")] = 'X';  // first occurrence: entry 3's new_id
  const LogCheck c = check_log(edited);
  EXPECT_FALSE(c.ok);
  EXPECT_FALSE(c.torn_tail);
  EXPECT_EQ(c.first_bad_seq, 3u) << c.problem;
  fs::remove(p);
}

TEST(EventLog, ADeletedEntryInTheMiddleIsFound) {
  const fs::path p = fresh("delete");
  const std::string text = five_entries(p);
  std::size_t a = 0;
  for (int i = 0; i < 3; ++i) a = text.find('\n', a) + 1;  // start of entry 4
  const std::size_t b = text.find('\n', a) + 1;
  const LogCheck c = check_log(text.substr(0, a) + text.substr(b));
  EXPECT_FALSE(c.ok);
  EXPECT_EQ(c.first_bad_seq, 4u) << c.problem;
  EXPECT_EQ(c.entries, 3u);
}

TEST(EventLog, ATornLastEntryAtEveryOffsetKeepsTheEarlierOnes) {
  const fs::path p = fresh("torn");
  const std::string text = five_entries(p);
  const std::size_t last = text.rfind('\n', text.size() - 2) + 1;
  int tried = 0;
  for (std::size_t n = last + 1; n < text.size(); ++n) {
    std::ofstream(p, std::ios::binary | std::ios::trunc) << text.substr(0, n);
    EventLog log(p.string());
    const LogCheck c = log.open();
    ASSERT_FALSE(c.ok) << n;
    EXPECT_TRUE(c.torn_tail) << n;
    EXPECT_EQ(c.entries, 4u) << n;
    // repaired: the incomplete line is cut off and the cut itself logged
    const LogCheck after = check_log(slurp(p));
    EXPECT_TRUE(after.ok) << after.problem;
    EXPECT_EQ(after.entries, 5u);
    ++tried;
  }
  EXPECT_GT(tried, 100);
  fs::remove(p);
}
