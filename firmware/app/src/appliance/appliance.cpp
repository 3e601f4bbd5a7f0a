// The appliance's start, its loop and the parameter sets it takes in force.
#include "appliance/appliance.hpp"

#include "param_schema_decl.hpp"

#include "appliance/params_apply.hpp"
#include "sw/core/error.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/version.hpp"

#include <limits>

namespace sw::app {

Appliance::Appliance(const Config& c)
    : c_(c), pool_(c.threads), wd_(static_cast<std::int64_t>(c.watchdog_stall_s * 1e9)),
      keeper_({c.data_dir, c.event_log, c.service_seal_key_sha256, metrological_items(c), c.watchdog_stall_s}) {
  pub_.sharpness = pub_.saturated_fraction = pub_.dark_fraction = pub_.soc_temp_c =
      std::numeric_limits<float>::quiet_NaN();  // nothing measured yet
  pub_.throttled = 0xFFFFFFFFu;
}

int Appliance::fail(int code, const std::string& why) {
  log_app_->error("{}", why);
  return code;
}

int Appliance::run() {
  std::string err;
  clock_ = hal::make_clock("monotonic");
  camera_ = hal::make_camera(c_.camera, *clock_, err);
  if (!camera_) return fail(kExitHardware, err);
  lines_ = hal::make_lines(c_.lines, *clock_, err);
  if (!lines_) return fail(kExitHardware, err);
  service::ParamSet factory;
  try {
    factory = factory_set(c_);
  } catch (const std::exception& e) {
    return fail(kExitConfig, std::string("factory parameter set: ") + e.what());
  }
  try {
    set_ = keeper_.open(factory);
    keeper_.log({"start", "box", "", set_.id,
                 std::string("firmware ") + build::kVersion + " (" + build::kGitHash + "), configuration sha256 " + c_.config_sha256,
                 false});
  } catch (const SealedConfigError& e) {
    return fail(kExitSealedConfig, e.what());
  } catch (const std::exception& e) {
    return fail(kExitStore, "data directory " + c_.data_dir + ": " + e.what());
  }
  const auto id = keeper_.identity();
  log_app_->info("parameter set '{}' ({}, generation {}), audit counter {}, {}", id.set_id, id.set_state,
                 id.generation, id.audit_counter, id.sealed ? "sealed" : "unsealed");
  keeper_.on_apply([this](const service::ParamSet& p) {
    std::lock_guard lk(mu_);
    pending_ = p;
    cv_.notify_all();
  });
  try {  // a set that fitted the stall limit it came in with, under a run configuration with a shorter one
    check_fits_watchdog(set_, c_.watchdog_stall_s);
  } catch (const std::exception& e) {
    log_app_->warn("parameter set '{}': {}", set_.id, e.what());
  }
  material_ = set_.i(service::key::kMaterialsDefault);
  build_measurer();
  capture_ = std::make_unique<CaptureCycle>(*camera_, *lines_, *clock_, capture_of(set_));
  pub_.material_index = static_cast<std::uint16_t>(material_);
  const ModbusServer::Limits limits{c_.modbus_max_connections, std::chrono::milliseconds(c_.modbus_idle_timeout_ms),
                                    std::chrono::milliseconds(c_.modbus_frame_timeout_ms)};
  server_ = std::make_unique<ModbusServer>(c_.modbus_bind, c_.modbus_port, limits,
                                           [this](int a, const std::vector<std::uint16_t>& v) { return on_write(a, v); });
  publish_status();  // the first client reads the real status (tare missing, sealed), not zeros
  if (const int code = open_ports()) return code;
  publish_status();
  log_app_->info("stereoweighd running: camera {}, lines {}, modbus tcp {}:{}, period {} s", camera_->describe(),
                 lines_->describe(), c_.modbus_bind, c_.modbus_port, set_.f64(service::key::kSchedulePeriodS));
  wd_.start();
  loop();
  wd_.stop();
  service_.stop();
  server_->stop();
  log_app_->info("stereoweighd stopped");
  return exit_code_;
}

int Appliance::open_ports() {
  std::string err;
  if (!server_->start(err)) return fail(kExitModbus, err);
  if (!c_.rtu.device.empty()) {
    ModbusServer::Rtu rtu = c_.rtu;
    rtu.baud = set_.i(service::key::kModbusBaud);
    rtu.parity = set_.s(service::key::kModbusParity)[0];
    rtu.slave_id = set_.i(service::key::kModbusSlaveId);
    switch (server_->start_rtu(rtu, err)) {
      case ModbusServer::RtuStart::kOk: break;
      case ModbusServer::RtuStart::kCannotOpen: return fail(kExitModbus, err);
      case ModbusServer::RtuStart::kNoRs485: return fail(kExitRs485, err);
    }
    log_modbus_->info("modbus rtu on {} ({} baud, parity {}, {} stop, slave {}{})", rtu.device, rtu.baud, rtu.parity,
                      rtu.stop_bits, rtu.slave_id, rtu.rs485 ? ", RS-485" : "");
  }
  if (!c_.service_device.empty()) {
    register_service_handlers(service_, keeper_, *this, {build::kVersion, build::kGitHash});
    if (!service_.start(c_.service_device, c_.service_serial, err)) return fail(kExitService, "service port: " + err);
    log_app_->info("service port on {} ({} baud)", c_.service_device, c_.service_serial.baud);
  }
  return 0;
}

// The image stored beside the tare in force, for the checks that compare a
// view with the tare's; without it they say unknown until the next tare.
void Appliance::load_tare_image() {
  if (!measurer_->has_tare()) return;
  try {
    if (auto img = keeper_.load_tare_image()) {
      measurer_->set_tare_rectified_image(std::move(*img));
      return;
    }
    log_measure_->info("no image stored with the tare: the view's sharpness is unknown until the next tare");
  } catch (const core::Error& e) {
    log_measure_->warn("the image stored with the tare refused: {}", e.what());
  }
}

void Appliance::build_measurer() {
  measurer_ = std::make_unique<Measurer>(calibration_of(set_), pool_, measurer_settings_of(set_));
  load_tare();
}

// The stored tare of the set in force; else, for replay and demos, the
// tare pair named in the configuration (taken anew at every start, never
// stored). A measurer that holds a tare the set does not name (a rollback
// to a set before it) drops it.
void Appliance::load_tare() {
  measurer_->clear_tare();
  tare_sha_.clear();
  std::string why;
  if (auto t = keeper_.load_tare(&why)) {
    try {
      measurer_->set_tare_map(std::move(*t));
      tare_sha_ = set_.s(service::key::kTareSha256);
      log_measure_->info("stored tare {}... in force", tare_sha_.substr(0, 16));
    } catch (const core::Error& e) {
      log_measure_->warn("stored tare refused: {}", e.what());
    }
    load_tare_image();
  } else if (!set_.s(service::key::kTareSha256).empty()) {
    log_measure_->warn("{}: take a tare (command 2) with the hopper empty", why);
  }
  if (!measurer_->has_tare() && !c_.tare_left.empty()) {
    try {
      measurer_->set_tare(core::read_png_gray(c_.tare_left), core::read_png_gray(c_.tare_right));
    } catch (const core::Error& e) {
      log_measure_->warn("tare from the configuration refused: {}", e.what());
    }
  }
  note_tare();
}

// Loop thread: a set that came into force (service port, Modbus) is applied
// between cycles. A new calibration or matcher needs a new tare.
void Appliance::apply_pending() {
  std::optional<service::ParamSet> p;
  {
    std::lock_guard lk(mu_);
    p.swap(pending_);
  }
  if (!p) return;
  const bool rebuild = changes_measuring(set_, *p);
  set_ = *p;
  if (rebuild) {
    build_measurer();
    log_measure_->info("parameter set '{}' in force: measurer rebuilt", set_.id);
  } else if (set_.s(service::key::kTareSha256) != tare_sha_) {
    load_tare();  // another tare named (a rollback), not the one just stored
    log_measure_->info("parameter set '{}' in force: its tare loaded", set_.id);
  } else {
    note_range();
    log_measure_->info("parameter set '{}' in force", set_.id);
  }
  capture_ =  // only the loop thread uses it (selftest and the service's captures run on it as jobs)
      std::make_unique<CaptureCycle>(*camera_, *lines_, *clock_, capture_of(set_));
}

// Under mu_.
void Appliance::clear_faults() {
  clear_ = false;
  pub_.count_camera_timeout = pub_.count_sync_skew = pub_.count_dark_frame = pub_.count_frozen_frame =
      pub_.count_measure_failed = 0;
  pub_.fault_code = 0;
  pub_.status = static_cast<std::uint16_t>(pub_.status & ~kCycleBits);
}

// Waits for a command, a queued job, a new set or the next period (200 ms
// at most, for the watchdog and the gate input); says what is due.
Appliance::Work Appliance::wait_for_work(std::chrono::steady_clock::time_point& next) {
  const double period_s = set_.f64(service::key::kSchedulePeriodS);
  const bool on_gate = set_.b(service::key::kScheduleOnGateClosed);
  Work w;
  std::unique_lock lk(mu_);
  const auto wake = period_s > 0 ? std::min(next, std::chrono::steady_clock::now() + std::chrono::milliseconds(200))
                                 : std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
  cv_.wait_until(lk, wake, [this] { return trigger_ || tare_ || clear_ || g_stop || pending_.has_value() || !jobs_.empty(); });
  w.jobs.swap(jobs_);
  if (clear_) clear_faults();
  bool gate_edge = false;
  if (on_gate) {
    const auto closed = lines_->get(hal::Input::kGateClosed);
    gate_edge = closed && *closed && !gate_was_closed_;
    if (closed) gate_was_closed_ = *closed;
    if (gate_edge) log_capture_->info("hopper gate closed: measuring");
  }
  const bool due = (period_s > 0 && std::chrono::steady_clock::now() >= next) || gate_edge;
  w.tare = tare_;
  w.measure = trigger_ || due;
  tare_ = trigger_ = false;
  if (due && !gate_edge) next += std::chrono::microseconds(static_cast<std::int64_t>(period_s * 1e6));
  if (due && next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now();
  measuring_ = w.tare || w.measure || !w.jobs.empty();
  return w;
}

void Appliance::loop() {
  auto next = std::chrono::steady_clock::now();
  while (!g_stop) {
    wd_.beat();
    apply_pending();
    Work w = wait_for_work(next);
    publish_status();
    if (g_stop) break;
    for (auto& job : w.jobs) job();  // service-port work that captures (tare survey, sphere check)
    if (w.tare) cycle(true);
    if (w.measure) cycle(false);
    if (good_cycle_) {
      good_cycle_ = false;
      try {
        keeper_.on_good_cycle();
      } catch (const std::exception& e) {  // the store or the log cannot write: the set stays on trial
        log_app_->error("the set on trial could not be confirmed: {}", e.what());
      }
    }
    {
      std::lock_guard lk(mu_);
      measuring_ = false;
    }
    publish_status();
  }
}

}  // namespace sw::app
