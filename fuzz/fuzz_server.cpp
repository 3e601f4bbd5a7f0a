// The service port's request handling (ServiceServer::handle_bytes), as an
// attacker or a bad cable sends it: frames of any type and id, repeats, bad
// payloads, routed to stand-in handlers for every message the protocol
// declares. A handler answers with zero values of its response's fields,
// or refuses, by the request payload's first byte: a ServiceError, another
// exception, a response missing its fields.
// Properties besides "no crash, no leak, no undefined behaviour": every
// answer is a whole response frame, and there is at most one per request
// frame.
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "service_port/service_server.hpp"
#include "sw/service/error.hpp"

using namespace sw::service;

namespace {
void require(bool ok) {
  if (!ok) std::abort();
}

Value zero_of(const std::string& t) {
  if (t == "f64") return 0.0;
  if (t == "str" || t == "bytes") return std::string();
  if (t == "hash") return std::string(32, '\0');
  return std::uint64_t{0};
}

sw::app::ServiceServer::Handler stand_in(const MessageSpec& m) {
  return [&m](const Fields& req) -> Fields {
    const std::uint64_t pick = req.empty() ? 0 : (req.begin()->second.index() == 0 ? std::get<0>(req.begin()->second) : 1);
    switch (pick % 4) {
      case 1: throw ServiceError(Err::k_busy, "stand-in: busy");
      case 2: throw std::runtime_error("stand-in: the store cannot write");
      case 3: return {};  // fields missing: the server must not send a malformed response
      default: break;
    }
    Fields f;
    for (const auto& fs : m.response) f[fs.name] = zero_of(fs.t);
    return f;
  };
}

void serve(sw::app::ServiceServer& s) {
  for (int type = 0; type < 256; ++type)
    if (const MessageSpec* m = find_message(type)) s.on(m->name, stand_in(*m));
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  sw::app::ServiceServer server;
  serve(server);
  FrameReader requests(2 * 4096 + 64);
  const std::size_t n_requests = requests.feed(in).size();
  const std::string out = server.handle_bytes(in);
  FrameReader answers(1 << 20);
  const auto frames = answers.feed(out);
  require(answers.dropped() == 0);
  require(frames.size() <= n_requests);
  for (const Frame& f : frames) require((f.flags & kFlagResponse) != 0);
  return 0;
}
