#include "service_port/service_server.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "service_decl.hpp"
#include "sw/service/error.hpp"

namespace sw::app {
namespace {
using service::Err;
using service::Fields;
using service::Frame;
constexpr std::size_t kCacheSize = 16;

std::string error_frame(const Frame& req, Err code, const std::string& msg) {
  const auto* spec = service::find_message("error");
  Frame f{1, req.type, service::kFlagResponse | service::kFlagError, req.request_id,
          service::encode_fields(spec->response, {{"code", std::uint64_t{static_cast<std::uint16_t>(code)}},
                                                  {"message", msg.substr(0, 1000)}})};
  return service::encode_frame(f);
}

}  // namespace

ServiceServer::~ServiceServer() { stop(); }

void ServiceServer::on(const std::string& name, Handler h) {
  const auto* m = service::find_message(name);
  if (!m) throw std::logic_error("no message '" + name + "' in the protocol");
  handlers_[m->type] = std::move(h);
}

void ServiceServer::after(const std::string& name, std::function<void()> f) {
  after_[service::find_message(name)->type] = std::move(f);
}

std::string ServiceServer::respond(const Frame& f, bool* run_after) {
  if (f.flags & service::kFlagResponse) return {};  // not a request: ignore
  if (f.version != service::decl::kProtocolVersion)
    return error_frame(f, Err::k_bad_version, "protocol version " + std::to_string(f.version) + " not supported; this box speaks " +
                                                  std::to_string(service::decl::kProtocolVersion));
  for (const auto& c : cache_)
    if (c.id == f.request_id && c.type == f.type && c.request == f.payload) return c.response;
  const auto* spec = service::find_message(f.type);
  const auto h = handlers_.find(f.type);
  std::string out;
  if (!spec || h == handlers_.end()) {
    out = error_frame(f, Err::k_unknown_type, "message type " + std::to_string(f.type) + " unknown");
  } else {
    try {
      const Fields req = service::decode_fields(spec->request, f.payload);
      const Fields resp = h->second(req);
      out = service::encode_frame({1, f.type, service::kFlagResponse, f.request_id, service::encode_fields(spec->response, resp)});
      if (run_after) *run_after = after_.count(f.type) > 0;
    } catch (const service::ServiceError& e) {
      out = error_frame(f, e.code(), e.what());
    } catch (const std::exception& e) {
      out = error_frame(f, Err::k_store_failed, e.what());
    }
  }
  cache_.push_back({f.request_id, f.type, f.payload, out});
  if (cache_.size() > kCacheSize) cache_.pop_front();
  if (f.type == static_cast<int>(service::decl::Msg::k_status) && spec) {
    try {
      status_interval_ms_ = static_cast<int>(service::u(service::decode_fields(spec->request, f.payload), "interval_ms"));
    } catch (const service::ServiceError&) {
    }
    next_status_ = std::chrono::steady_clock::now() + std::chrono::milliseconds(status_interval_ms_);
  }
  return out;
}

std::string ServiceServer::handle_bytes(const std::string& wire) {
  std::string out;
  for (const Frame& f : reader_.feed(wire)) out += respond(f, nullptr);
  return out;
}

bool ServiceServer::start(const std::string& device, const hal::SerialSettings& s, std::string& error) {
  std::string warning;
  if (!port_.open(device, s, error, warning)) return false;
  if (!warning.empty()) spdlog::warn("service port: {}", warning);
  stop_ = false;
  thread_ = std::thread([this] { loop(); });
  return true;
}

void ServiceServer::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  port_.close();
}

void ServiceServer::loop() {
  std::uint8_t buf[4096];
  while (!stop_) {
    const long n = port_.read(buf, sizeof buf, 50);
    if (n < 0) {
      // A pulled USB adapter: wait for it instead of spinning.
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      continue;
    }
    if (n > 0) {
      for (const Frame& f : reader_.feed(std::string(reinterpret_cast<const char*>(buf), static_cast<std::size_t>(n)))) {
        bool run_after = false;
        const std::string out = respond(f, &run_after);
        if (!out.empty()) port_.write(reinterpret_cast<const std::uint8_t*>(out.data()), out.size());
        if (run_after) after_[f.type]();
      }
    }
    if (status_interval_ms_ > 0 && std::chrono::steady_clock::now() >= next_status_) {
      next_status_ += std::chrono::milliseconds(status_interval_ms_);
      const auto* spec = service::find_message("status");
      const auto h = handlers_.find(spec->type);
      if (h != handlers_.end()) {
        try {
          const std::string out = service::encode_frame(
              {1, static_cast<std::uint8_t>(spec->type), service::kFlagResponse | service::kFlagUnsolicited, 0,
               service::encode_fields(spec->response, h->second({{"interval_ms", std::uint64_t{0}}}))});
          port_.write(reinterpret_cast<const std::uint8_t*>(out.data()), out.size());
        } catch (const std::exception&) {
        }
      }
    }
  }
}

}  // namespace sw::app
