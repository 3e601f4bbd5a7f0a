// Bytes from the service port, as an attacker or a bad cable sends them.
// Properties checked besides "no crash, no leak, no undefined behaviour":
// COBS round-trips, a decoded frame re-encodes to the same bytes, a payload
// that decodes re-encodes to itself, and a container either decodes or is
// refused with ServiceError (never anything else); the same bytes as an
// event log on disk are repaired by EventLog::open so that the next entry
// ends the file whole.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "sw/service/codec.hpp"
#include "sw/service/container.hpp"
#include "sw/service/error.hpp"
#include "sw/service/event_log.hpp"
#include "sw/service/files.hpp"
#include "sw/service/frame.hpp"
#include "sw/service/param_set.hpp"

using namespace sw::service;

namespace {
void require(bool ok) {
  if (!ok) std::abort();
}

void parse_payload(const Frame& f) {
  const MessageSpec* m = find_message(f.type);
  if (!m) return;
  for (const auto* spec : {&m->request, &m->response}) {
    try {
      const Fields fields = decode_fields(*spec, f.payload);
      require(encode_fields(*spec, fields) == f.payload);
    } catch (const ServiceError&) {
    }
  }
}
// A file of its own per process, in memory where there is one (EventLog
// fsyncs every entry).
const std::string& log_path() {
  static const std::string p = std::string(::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp") + "/sw-fuzz-log-" +
                               std::to_string(::getpid());
  return p;
}

void open_as_log(const std::string& in) {
  std::ofstream(log_path(), std::ios::binary | std::ios::trunc) << in;
  const CheckOptions o{std::string(32, 'k'), 1, 0};
  EventLog log(log_path());
  (void)log.open(o);
  const std::uint64_t seq = log.append({"fuzz", "fuzz", "", "", "", false});
  const std::string after = read_file(log_path()).value_or("");
  const LogCheck c = check_log(after, o);
  require(c.tail_seq == seq && c.whole_bytes == after.size() && c.tail_hash == log.last_hash());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  // The stream as the box's reader sees it, split at every delimiter.
  FrameReader reader(2 * 4096 + 64);
  for (const Frame& f : reader.feed(in)) {
    parse_payload(f);
    const std::string again = encode_frame(f);
    FrameReader r2(1 << 20);
    const auto back = r2.feed(again);
    require(back.size() == 1 && back[0].payload == f.payload && back[0].type == f.type &&
            back[0].request_id == f.request_id);
  }
  // COBS itself.
  require(cobs_decode(cobs_encode(in)) == in);
  // The same bytes as a parameter-set file and as an event log.
  try {
    (void)ParamSet::from_container(in);
  } catch (const ServiceError&) {
  }
  (void)check_log(in);
  (void)check_log(in, {std::string(32, 'k'), 1, 3});
  open_as_log(in);
  return 0;
}
