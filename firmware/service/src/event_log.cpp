#include "sw/service/event_log.hpp"

#include "sw/service/files.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "sw/service/sha256.hpp"

namespace sw::service {
namespace {
using json = nlohmann::json;
const std::string kZero(64, '0');

std::string now_iso() {
  const auto t = std::chrono::system_clock::now();
  const std::time_t s = std::chrono::system_clock::to_time_t(t);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(t.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&s, &tm);
  char b[64];
  std::snprintf(b, sizeof b, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return b;
}

}  // namespace

LogCheck check_log(const std::string& text) {
  LogCheck c;
  c.last_hash = kZero;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t nl = text.find('\n', at);
    const bool last = nl == std::string::npos || nl + 1 == text.size();
    const std::string line = text.substr(at, nl == std::string::npos ? std::string::npos : nl - at);
    auto broken = [&](const std::string& why) {
      c.ok = false;
      c.first_bad_seq = c.last_seq + 1;
      c.problem = why;
      // Only an incomplete final line is a power cut; anything else is damage.
      c.torn_tail = nl == std::string::npos;
    };
    if (nl == std::string::npos) {
      broken("the last entry is incomplete (" + std::to_string(line.size()) + " bytes without an end of line)");
      return c;
    }
    const std::size_t tab = line.rfind('\t');
    if (tab == std::string::npos || line.size() - tab - 1 != 64) {
      broken("entry after seq " + std::to_string(c.last_seq) + " has no hash");
      return c;
    }
    const std::string body = line.substr(0, tab), h = line.substr(tab + 1);
    if (hex(sha256(body)) != h) {
      broken("entry after seq " + std::to_string(c.last_seq) + ": its hash does not match its content (edited)");
      return c;
    }
    json j;
    try {
      j = json::parse(body);
    } catch (const json::exception&) {
      broken("entry after seq " + std::to_string(c.last_seq) + " is not JSON");
      return c;
    }
    const auto seq = j.value("seq", std::uint64_t{0});
    if (seq != c.last_seq + 1 || j.value("prev", std::string()) != c.last_hash) {
      broken("entry with seq " + std::to_string(seq) + " does not follow seq " + std::to_string(c.last_seq) +
             " (an entry was removed or reordered)");
      return c;
    }
    c.last_seq = seq;
    c.last_hash = h;
    ++c.entries;
    if (j.value("metrological", false)) ++c.audit_counter;
    (void)last;
    at = nl + 1;
  }
  return c;
}

EventLog::EventLog(std::string path) : path_(std::move(path)) {}

LogCheck EventLog::open() {
  const std::string text = read_file(path_).value_or("");
  LogCheck c = check_log(text);
  seq_ = c.last_seq;
  prev_ = c.last_hash;
  audit_ = c.audit_counter;
  if (c.ok) return c;
  if (c.torn_tail) {
    // Cut the incomplete line off; the entries before it are intact.
    const std::size_t keep = text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1;
    if (::truncate(path_.c_str(), static_cast<off_t>(keep)) != 0)
      throw std::runtime_error("cannot repair " + path_ + ": " + std::strerror(errno));
    append({"log_torn_tail", "box", "", "", c.problem + "; cut off after seq " + std::to_string(c.last_seq), false});
    return c;
  }
  // Broken in the middle: nothing is removed. The chain continues from the
  // last line as stored, so new entries stay verifiable on their own.
  const std::size_t end = text.size() - 1, start = text.rfind('\n', end - 1);
  const std::string line = text.substr(start == std::string::npos ? 0 : start + 1, end - (start == std::string::npos ? 0 : start + 1));
  const std::size_t tab = line.rfind('\t');
  try {
    const json j = json::parse(line.substr(0, tab));
    seq_ = j.value("seq", seq_);
    prev_ = line.substr(tab + 1);
  } catch (const json::exception&) {
  }
  append({"log_damaged", "box", "", "", c.problem, true});
  return c;
}

std::uint64_t EventLog::append(const LogEvent& e) {
  json body = {{"seq", seq_ + 1},       {"time", now_iso()},   {"type", e.type},
               {"source", e.source},    {"old_id", e.old_id},  {"new_id", e.new_id},
               {"metrological", e.metrological}, {"details", e.details}, {"prev", prev_.empty() ? kZero : prev_}};
  const std::string b = body.dump();
  const std::string h = hex(sha256(b));
  const std::string line = b + "\t" + h + "\n";
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error("cannot open " + path_ + ": " + std::strerror(errno));
  const bool ok = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size()) && ::fsync(fd) == 0;
  ::close(fd);
  if (!ok) throw std::runtime_error("cannot append to " + path_ + ": " + std::strerror(errno));
  ++seq_;
  prev_ = h;
  if (e.metrological) ++audit_;
  return seq_;
}

std::string EventLog::read_from(std::uint64_t from, std::size_t max_bytes) const {
  std::ifstream in(path_, std::ios::binary);
  std::string line, out;
  std::uint64_t n = 0;
  while (std::getline(in, line)) {
    ++n;  // line number == seq for an intact log
    if (n < from) continue;
    if (out.size() + line.size() + 1 > max_bytes) break;
    out += line + "\n";
  }
  return out;
}

}  // namespace sw::service
