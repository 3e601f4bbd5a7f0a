#pragma once
// The service port: frames in, one handler per message type, frames out.
// Its own thread, reading the serial port with a short timeout so that stop()
// is prompt. A repeated request (same id and bytes: the client retried after
// a lost answer) is answered from a cache, never executed twice.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <string>
#include <thread>

#include "sw/hal/serial_port.hpp"
#include "sw/service/codec.hpp"
#include "sw/service/frame.hpp"

namespace sw::app {

class ServiceServer {
 public:
  using Handler = std::function<service::Fields(const service::Fields& request)>;

  ServiceServer() = default;
  ~ServiceServer();
  ServiceServer(const ServiceServer&) = delete;
  ServiceServer& operator=(const ServiceServer&) = delete;

  // By message name (declarations/protocol.json); throws std::logic_error for
  // a name the protocol does not declare.
  void on(const std::string& name, Handler h);
  // After the response to this request has been sent (reboot).
  void after(const std::string& name, std::function<void()> f);

  bool start(const std::string& device, const hal::SerialSettings& s, std::string& error);
  void stop();

  // What a request does, without the port: the fuzz target and the tests
  // drive the decoder through here. Returns the encoded response frames.
  std::string handle_bytes(const std::string& wire);
  [[nodiscard]] std::uint64_t frames_dropped() const { return reader_.dropped(); }

 private:
  std::string respond(const service::Frame& f, bool* run_after);
  void loop();

  std::map<int, Handler> handlers_;
  std::map<int, std::function<void()>> after_;
  hal::SerialPort port_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  service::FrameReader reader_{2 * 4096 + 64};
  struct Cached {
    std::uint16_t id;
    std::uint8_t type;
    std::string request, response;
  };
  std::deque<Cached> cache_;
  std::chrono::steady_clock::time_point next_status_{};
  int status_interval_ms_ = 0;
};

}  // namespace sw::app
