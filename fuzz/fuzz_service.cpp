// Bytes from the service port, as an attacker or a bad cable sends them.
// Properties checked besides "no crash, no leak, no undefined behaviour":
// COBS round-trips, a decoded frame re-encodes to the same bytes, a payload
// that decodes re-encodes to itself, and a container either decodes or is
// refused with ServiceError (never anything else).
#include <cstdint>
#include <cstdlib>
#include <string>

#include "sw/service/codec.hpp"
#include "sw/service/container.hpp"
#include "sw/service/error.hpp"
#include "sw/service/event_log.hpp"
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
  return 0;
}
