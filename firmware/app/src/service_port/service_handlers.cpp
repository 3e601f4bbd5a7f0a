#include "service_port/service_handlers.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "service_decl.hpp"
#include "sw/service/error.hpp"

namespace sw::app {
namespace {
using service::Err;
using service::Fields;
using service::ServiceError;
using U = std::uint64_t;

std::string digest_bytes(const service::Digest& d) { return {reinterpret_cast<const char*>(d.data()), d.size()}; }
service::Digest to_digest(const std::string& s) {
  service::Digest d{};
  std::copy_n(s.begin(), std::min<std::size_t>(s.size(), 32), d.begin());
  return d;
}
std::string piece(const std::string& all, U offset, U max) {
  if (offset > all.size()) throw ServiceError(Err::k_out_of_range, "offset past the end (" + std::to_string(all.size()) + " bytes)");
  return all.substr(offset, std::min<U>(max, service::decl::kMaxPayload - 64));
}
constexpr const char* kSource = "service";

// The settings keeper's messages: identity, settings, parameter-set
// transfer, the event log, the seal.
void register_settings_handlers(ServiceServer& srv, SettingsKeeper& k, const FirmwareId& fw) {
  srv.on("identify", [&k, fw](const Fields&) {
    const Identity id = k.identity();
    return Fields{{"protocol_version", U{service::decl::kProtocolVersion}}, {"fw_version", fw.version},
                  {"fw_hash", fw.hash}, {"schema_version", U(service::Schema::get().version())},
                  {"set_id", id.set_id}, {"set_sha256", digest_bytes(id.set_sha256)}, {"set_state", id.set_state},
                  {"audit_counter", id.audit_counter}, {"sealed", U{id.sealed}}, {"max_payload", U{service::decl::kMaxPayload}},
                  {"audit_trail_broken", U{id.audit_trail_broken}}, {"audit_trail_why", id.audit_trail_why}};
  });
  srv.on("get_setting", [&k](const Fields& r) {
    const std::string key = service::s(r, "key");
    const service::ParamSet p = k.current();
    const auto* f = service::Schema::get().find(key);
    if (!f) throw ServiceError(Err::k_not_found, "unknown setting '" + key + "'");
    return Fields{{"value", p.at(key).dump()}, {"metrological", U{f->metrological}}};
  });
  srv.on("set_setting", [&k](const Fields& r) {
    nlohmann::json v;
    try {
      v = nlohmann::json::parse(service::s(r, "value"));
    } catch (const nlohmann::json::exception&) {
      throw ServiceError(Err::k_bad_request, "value must be JSON text (e.g. 1.5, true, \"E\", [1,2,3])");
    }
    const service::ParamSet p = k.change(service::s(r, "key"), v, kSource);
    return Fields{{"set_id", p.id}, {"set_sha256", digest_bytes(p.sha256)}};
  });
  srv.on("upload_begin", [&k](const Fields& r) {
    return Fields{{"offset", U{k.upload_begin(static_cast<std::uint32_t>(service::u(r, "size")), to_digest(service::s(r, "sha256")))}}};
  });
  srv.on("upload_chunk", [&k](const Fields& r) {
    return Fields{{"offset", U{k.upload_chunk(static_cast<std::uint32_t>(service::u(r, "offset")), service::s(r, "data"))}}};
  });
  srv.on("upload_verify", [&k](const Fields&) {
    const auto v = k.upload_verify();
    return Fields{{"sha256", digest_bytes(v.sha256)}, {"set_id", v.set_id}, {"schema_version", U(v.schema_version)}};
  });
  srv.on("commit", [&k](const Fields&) {
    const service::ParamSet p = k.upload_commit(kSource);
    return Fields{{"set_id", p.id}, {"state", k.identity().set_state}};
  });
  srv.on("confirm", [&k](const Fields&) { return Fields{{"set_id", k.confirm(kSource).id}}; });
  srv.on("rollback", [&k](const Fields&) { return Fields{{"set_id", k.rollback(kSource).id}}; });
  srv.on("download", [&k](const Fields& r) {
    const std::string all = k.active_bytes();
    return Fields{{"total", U(all.size())}, {"data", piece(all, service::u(r, "offset"), service::u(r, "max"))}};
  });
  srv.on("log_read", [&k](const Fields& r) {
    const std::size_t max = std::min<std::size_t>(service::u(r, "max"), service::decl::kMaxPayload - 64);
    return Fields{{"last_seq", U{k.log_last_seq()}}, {"lines", k.log_lines(service::u(r, "from_seq"), max)}};
  });
  srv.on("seal", [&k](const Fields&) { return Fields{{"sealed", U{k.seal(kSource)}}}; });
  srv.on("unseal", [&k](const Fields& r) { return Fields{{"sealed", U{k.unseal(service::s(r, "key"), kSource)}}}; });
}

// The running box's messages: trigger, results, pictures, captures, checks.
void register_box_handlers(ServiceServer& srv, ApplianceHooks& box) {
  srv.on("reboot", [](const Fields&) { return Fields{}; });
  srv.after("reboot", [&box] { box.reboot(); });
  srv.on("trigger", [&box](const Fields&) { return Fields{{"queued", U{box.trigger()}}}; });
  srv.on("last_result", [&box](const Fields&) {
    const auto x = box.last_result();
    return Fields{{"seq", U{x.seq}},          {"time_ms", x.time_ms},       {"volume_m3", x.volume_m3},
                  {"mass_kg", x.mass_kg},     {"level_m", x.level_m},       {"quality", x.quality},
                  {"status", U{x.status}},    {"fault_code", U{x.fault_code}}};
  });
  srv.on("status", [&box](const Fields&) {
    const auto x = box.last_result();
    return Fields{{"status", U{x.status}}, {"fault_code", U{x.fault_code}}, {"seq", U{x.seq}}, {"uptime_s", U{box.uptime_s()}}};
  });
  srv.on("image", [&box](const Fields& r) {
    const U kind = service::u(r, "kind");
    if (kind >= service::decl::kImageKinds)
      throw ServiceError(Err::k_not_found, "image kinds are 0.." + std::to_string(service::decl::kImageKinds - 1));
    std::uint32_t seq = 0;
    const std::string png = box.image_png(static_cast<service::decl::ImageKind>(kind), &seq);
    if (png.empty()) throw ServiceError(Err::k_not_found, "no measurement yet: trigger one first");
    if (service::u(r, "seq") != 0 && service::u(r, "seq") != seq)
      throw ServiceError(Err::k_not_found, "measurement " + std::to_string(service::u(r, "seq")) +
                                               " was replaced by " + std::to_string(seq) + ": start again");
    return Fields{{"seq", U{seq}}, {"total", U(png.size())}, {"data", piece(png, service::u(r, "offset"), service::u(r, "max"))}};
  });
  srv.on("selftest", [&box](const Fields&) {
    bool ok = false;
    const std::string report = box.selftest(&ok);
    return Fields{{"ok", U{ok}}, {"report", report}};
  });
  srv.on("take_tare", [&box](const Fields& r) {
    const U n = service::u(r, "count");
    if (n < 1 || n > 16) throw ServiceError(Err::k_out_of_range, "count must be 1..16 captures");
    const auto t = box.take_tare(static_cast<int>(n));
    return Fields{{"set_id", t.set_id}, {"camera_height_m", t.camera_height_m}, {"tilt_deg", t.tilt_deg},
                  {"coverage", t.coverage}, {"captures", U(t.captures)}};
  });
  srv.on("capture", [&box](const Fields&) {
    const auto c = box.capture_raw();
    return Fields{{"seq", U{c.seq}}, {"width", U(c.width)}, {"height", U(c.height)}};
  });
  srv.on("check_sphere", [&box](const Fields& r) {
    const double nominal = service::d(r, "diameter_m");
    if (!(nominal > 0.005 && nominal < 10)) throw ServiceError(Err::k_out_of_range, "diameter_m must be 0.005..10 m");
    const auto c = box.check_sphere();
    return Fields{{"measured_m", c.diameter_m}, {"error_pct", 100.0 * (c.diameter_m / nominal - 1.0)},
                  {"points", U(c.points)}, {"rms_mm", 1000.0 * c.rms_m}, {"seq", U{c.seq}}};
  });
}

}  // namespace

void register_service_handlers(ServiceServer& srv, SettingsKeeper& k, ApplianceHooks& box, const FirmwareId& fw) {
  register_settings_handlers(srv, k, fw);
  register_box_handlers(srv, box);
}

}  // namespace sw::app
