// The appliance loop: capture, measure, publish; on a period and on Modbus
// commands, one measurement at a time, faults counted and reported, the
// previous good result kept in force.
#include "run_cmd.hpp"

#include <signal.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <mutex>

#include "capture.hpp"
#include "measurer.hpp"
#include "modbus_map.hpp"
#include "modbus_server.hpp"
#include "sw/core/image/error.hpp"
#include "sw/core/image/png_io.hpp"
#include "sw/hal/camera.hpp"
#include "sw/hal/lines.hpp"
#include "thread_pool.hpp"
#include "watchdog.hpp"

namespace sw::app {
namespace {

namespace mm = modbus_map;
using json = nlohmann::json;

// Exit codes of `run` (documented in the README).
constexpr int kExitConfig = 20;    // the configuration is invalid
constexpr int kExitHardware = 21;  // a backend could not be opened
constexpr int kExitModbus = 22;    // the Modbus port could not be opened

struct Config {
  std::string camera = "replay:", lines = "sim", calibration, tare_left, tare_right;
  std::string bind = "127.0.0.1";
  int port = 1502;
  ModbusServer::Rtu rtu;  // device empty: no RTU
  double period_s = 0;  // 0: on command only
  bool on_gate_closed = false;  // measure when the hopper gate input closes
  CaptureParams capture;
  int material = 1;
  int threads = 2;
  double stall_s = 20;
  std::string log_level = "info";
  std::map<std::string, std::string> module_levels;  // e.g. {"modbus": "debug"}
};

// Validated at start: unknown keys and values out of range are refused
// with the key named, before anything touches hardware.
Config load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error(core::ErrorCode::kIo, "cannot read config " + path);
  json j;
  try {
    j = json::parse(in);
  } catch (const std::exception& e) {
    throw core::Error(core::ErrorCode::kFormat, path + ": not JSON: " + e.what());
  }
  const std::set<std::string> known = {"camera", "lines", "calibration", "tare", "modbus", "schedule", "capture",
                                       "material", "threads", "watchdog", "log"};
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known.count(it.key())) throw core::Error(core::ErrorCode::kFormat, path + ": unknown key '" + it.key() + "'");
  Config c;
  auto need = [&](const char* key) {
    if (!j.contains(key)) throw core::Error(core::ErrorCode::kFormat, path + ": missing key '" + key + "'");
    return j[key];
  };
  try {
    c.camera = need("camera").get<std::string>();
    c.lines = j.value("lines", c.lines);
    c.calibration = need("calibration").get<std::string>();
    if (j.contains("tare")) {
      c.tare_left = j["tare"].at("left").get<std::string>();
      c.tare_right = j["tare"].at("right").get<std::string>();
    }
    if (j.contains("modbus")) {
      const auto& m = j["modbus"];
      c.bind = m.value("bind", c.bind);
      c.port = m.value("port", c.port);
      if (m.contains("rtu")) {
        const auto& r = m["rtu"];
        c.rtu.device = r.at("device").get<std::string>();
        c.rtu.baud = r.value("baud", c.rtu.baud);
        const std::string par = r.value("parity", std::string("E"));
        c.rtu.parity = par.empty() ? 'E' : par[0];
        c.rtu.stop_bits = r.value("stop_bits", c.rtu.stop_bits);
        c.rtu.slave_id = r.value("slave_id", c.rtu.slave_id);
        c.rtu.rs485 = r.value("rs485", false);
      }
    }
    if (j.contains("schedule")) {
      c.period_s = j["schedule"].value("period_s", 0.0);
      c.on_gate_closed = j["schedule"].value("on_gate_closed", false);
    }
    if (j.contains("log")) {
      c.log_level = j["log"].value("level", c.log_level);
      if (j["log"].contains("modules"))
        for (auto it = j["log"]["modules"].begin(); it != j["log"]["modules"].end(); ++it)
          c.module_levels[it.key()] = it.value().get<std::string>();
    }
    if (j.contains("capture")) {
      const auto& k = j["capture"];
      c.capture.settle_ns = static_cast<std::int64_t>(k.value("settle_ms", 5.0) * 1e6);
      c.capture.pulse_ns = static_cast<std::int64_t>(k.value("pulse_us", 100.0) * 1e3);
      c.capture.timeout_ns = static_cast<std::int64_t>(k.value("timeout_ms", 1000.0) * 1e6);
      c.capture.skew_limit_ns = static_cast<std::int64_t>(k.value("skew_limit_us", 200.0) * 1e3);
      c.capture.retries = k.value("retries", 2);
      c.capture.led_max_duty = k.value("led_max_duty", 0.5);
    }
    c.material = j.value("material", c.material);
    c.threads = j.value("threads", c.threads);
    if (j.contains("watchdog")) c.stall_s = j["watchdog"].value("stall_s", c.stall_s);
  } catch (const json::exception& e) {
    throw core::Error(core::ErrorCode::kFormat, path + ": " + e.what());
  }
  auto range = [&](bool ok, const std::string& what) {
    if (!ok) throw core::Error(core::ErrorCode::kInvalidArgument, path + ": " + what);
  };
  range(c.port > 0 && c.port < 65536, "modbus.port must be 1..65535");
  if (!c.rtu.device.empty()) {
    range(c.rtu.parity == 'N' || c.rtu.parity == 'E' || c.rtu.parity == 'O', "modbus.rtu.parity must be N, E or O");
    range(c.rtu.stop_bits == 1 || c.rtu.stop_bits == 2, "modbus.rtu.stop_bits must be 1 or 2");
    range(c.rtu.slave_id >= 1 && c.rtu.slave_id <= 247, "modbus.rtu.slave_id must be 1..247");
    range(c.rtu.baud >= 1200 && c.rtu.baud <= 921600, "modbus.rtu.baud must be 1200..921600");
  }
  range(c.period_s >= 0 && c.period_s <= 86400, "schedule.period_s must be 0..86400");
  range(c.capture.retries >= 0 && c.capture.retries <= 10, "capture.retries must be 0..10");
  range(c.capture.led_max_duty > 0 && c.capture.led_max_duty <= 1, "capture.led_max_duty must be in (0, 1]");
  range(c.capture.timeout_ns > 0 && c.capture.skew_limit_ns >= 0, "capture times must be positive");
  range(c.material >= mm::kMaterialMin && c.material <= mm::kMaterialMax, "material must be 0..2");
  range(c.threads >= 1 && c.threads <= 64, "threads must be 1..64");
  range(c.stall_s > 0, "watchdog.stall_s must be > 0");
  for (const auto& [m, lv] : c.module_levels) {
    range(m == "app" || m == "capture" || m == "measure" || m == "modbus", "log.modules: unknown module '" + m + "'");
    range(spdlog::level::from_str(lv) != spdlog::level::off || lv == "off", "log level '" + lv + "' unknown");
  }
  range(spdlog::level::from_str(c.log_level) != spdlog::level::off || c.log_level == "off", "log.level unknown");
  return c;
}

std::atomic<bool> g_stop{false};

// One logger per module, to stderr (journald reads it), levels from the config.
std::shared_ptr<spdlog::logger> module_logger(const std::string& name) {
  auto l = spdlog::get(name);
  return l ? l : spdlog::stderr_logger_mt(name);
}

void apply_log_levels(const Config& c) {
  for (const char* m : {"app", "capture", "measure", "modbus"}) {
    auto l = module_logger(m);
    const auto it = c.module_levels.find(m);
    l->set_level(spdlog::level::from_str(it != c.module_levels.end() ? it->second : c.log_level));
  }
}

class Appliance {
 public:
  explicit Appliance(const Config& c)
      : c_(c), pool_(c.threads), wd_(static_cast<std::int64_t>(c.stall_s * 1e9)), material_(c.material) {}

  int run() {
    std::string err;
    clock_ = hal::make_clock("monotonic");
    camera_ = hal::make_camera(c_.camera, *clock_, err);
    if (!camera_) return fail(kExitHardware, err);
    lines_ = hal::make_lines(c_.lines, *clock_, err);
    if (!lines_) return fail(kExitHardware, err);
    measurer_ = std::make_unique<Measurer>(core::read_calibration(c_.calibration), pool_);
    if (!c_.tare_left.empty()) {
      try {
        measurer_->set_tare(core::read_png_gray(c_.tare_left), core::read_png_gray(c_.tare_right));
      } catch (const core::Error& e) {
        log_measure_->warn("tare from the configuration refused: {}", e.what());
      }
    }
    capture_ = std::make_unique<CaptureCycle>(*camera_, *lines_, *clock_, c_.capture);
    pub_.material_index = static_cast<std::uint16_t>(c_.material);
    server_ = std::make_unique<ModbusServer>(c_.bind, c_.port, [this](int a, std::uint16_t v) { return on_write(a, v); });
    if (!server_->start(err)) return fail(kExitModbus, err);
    if (!c_.rtu.device.empty()) {
      if (!server_->start_rtu(c_.rtu, err)) return fail(kExitModbus, err);
      if (!err.empty()) log_modbus_->warn("{}", err);
      log_modbus_->info("modbus rtu on {} ({} baud, parity {}, {} stop, slave {})", c_.rtu.device, c_.rtu.baud, c_.rtu.parity,
                   c_.rtu.stop_bits, c_.rtu.slave_id);
    }
    publish_status();
    log_app_->info("stereoweighd running: camera {}, lines {}, modbus tcp {}:{}, period {} s", camera_->describe(),
                   lines_->describe(), c_.bind, c_.port, c_.period_s);
    wd_.start();
    loop();
    wd_.stop();
    server_->stop();
    log_app_->info("stereoweighd stopped");
    return 0;
  }

 private:
  int fail(int code, const std::string& why) {
    log_app_->error("{}", why);
    return code;
  }

  // Runs on the Modbus thread: validate, queue, answer.
  int on_write(int address, std::uint16_t v) {
    std::lock_guard lk(mu_);
    if (address == mm::kHr_command) {
      if (v == mm::kCommand_trigger) {
        trigger_ = true;
      } else if (v == mm::kCommand_take_tare) {
        if (measuring_) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
        tare_ = true;
      } else if (v == mm::kCommand_clear_faults) {
        clear_ = true;
      } else {
        return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
      }
    } else if (address == mm::kHr_material) {
      if (v < mm::kMaterialMin || v > mm::kMaterialMax) return MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE;
      if (measuring_) return MODBUS_EXCEPTION_SLAVE_OR_SERVER_BUSY;
      material_ = v;
    }
    cv_.notify_all();
    return 0;
  }

  void publish_status() {
    std::uint16_t s = pub_.status & static_cast<std::uint16_t>(~(mm::kStatus_measuring | mm::kStatus_tare_missing));
    if (measuring_) s |= mm::kStatus_measuring;
    if (!measurer_->has_tare()) s |= mm::kStatus_tare_missing;
    pub_.status = s;
    server_->publish(pub_);
  }

  void set_fault(std::uint16_t code, std::uint16_t bit, std::uint32_t* counter) {
    if (counter) ++*counter;
    log_capture_->warn("fault {}", code);
    pub_.fault_code = code;
    pub_.status = static_cast<std::uint16_t>((pub_.status & ~kCycleBits) | bit | mm::kStatus_fault);
  }

  static constexpr std::uint16_t kCycleBits = mm::kStatus_fault | mm::kStatus_camera_timeout | mm::kStatus_sync_skew |
                                              mm::kStatus_dark_frame | mm::kStatus_frozen_frame | mm::kStatus_low_quality;

  void cycle(bool take_tare) {
    const auto t_capture = std::chrono::system_clock::now();
    CaptureOutcome o = capture_->capture();
    // Pairs discarded for skew count even when a later retry succeeds.
    pub_.count_sync_skew += static_cast<std::uint32_t>(o.skew_discarded);
    struct FaultRow {
      CaptureFault fault;
      std::uint16_t code, bit;
      std::uint32_t Published::*counter;  // null: already counted (skew, above)
    };
    static constexpr FaultRow kFaults[] = {
        {CaptureFault::kTimeout, mm::kFault_camera_timeout, mm::kStatus_camera_timeout, &Published::count_camera_timeout},
        {CaptureFault::kLines, mm::kFault_camera_timeout, mm::kStatus_camera_timeout, &Published::count_camera_timeout},
        {CaptureFault::kSkew, mm::kFault_sync_skew, mm::kStatus_sync_skew, nullptr},
        {CaptureFault::kDark, mm::kFault_dark_frame, mm::kStatus_dark_frame, &Published::count_dark_frame},
        {CaptureFault::kFrozen, mm::kFault_frozen_frame, mm::kStatus_frozen_frame, &Published::count_frozen_frame},
    };
    for (const FaultRow& f : kFaults)
      if (f.fault == o.fault) {
        set_fault(f.code, f.bit, f.counter ? &(pub_.*f.counter) : nullptr);
        return;
      }
    try {
      if (take_tare) {
        measurer_->set_tare(o.pair.left.image, o.pair.right.image);
        pub_.status = static_cast<std::uint16_t>(pub_.status & ~kCycleBits);
        pub_.fault_code = 0;
        log_measure_->info("tare taken");
        return;
      }
      if (!measurer_->has_tare()) {
        pub_.fault_code = mm::kFault_tare_missing;
        pub_.status |= mm::kStatus_fault;
        return;
      }
      static const char* names[] = {"coarse", "medium", "fine"};
      const Measurement m = measurer_->measure(o.pair.left.image, o.pair.right.image, core::find_material(names[material_]));
      ++pub_.seq;
      ++pub_.measurements_total;
      pub_.capture_time_ms = static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::milliseconds>(t_capture.time_since_epoch()).count());
      pub_.volume_m3 = static_cast<float>(m.volume.volume_m3);
      pub_.mass_kg = static_cast<float>(m.mass.mass_kg);
      pub_.level_m = static_cast<float>(m.volume.max_height_m);
      pub_.quality = static_cast<float>(m.volume.valid_fraction);
      pub_.material_index = static_cast<std::uint16_t>(material_);
      pub_.fault_code = 0;
      pub_.status = static_cast<std::uint16_t>((pub_.status & ~kCycleBits) | mm::kStatus_valid);
    } catch (const core::Error& e) {
      log_measure_->warn("measurement refused: {}", e.what());
      set_fault(mm::kFault_measure_refused, mm::kStatus_low_quality, &pub_.count_measure_failed);
    }
  }

  void loop() {
    auto next = std::chrono::steady_clock::now();
    while (!g_stop) {
      wd_.beat();
      bool do_tare = false, do_measure = false;
      {
        std::unique_lock lk(mu_);
        const auto wake = c_.period_s > 0 ? next : std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
        cv_.wait_until(lk, wake, [this] { return trigger_ || tare_ || clear_ || g_stop; });
        if (clear_) {
          clear_ = false;
          pub_.count_camera_timeout = pub_.count_sync_skew = pub_.count_dark_frame = pub_.count_frozen_frame =
              pub_.count_measure_failed = 0;
          pub_.fault_code = 0;
          pub_.status = static_cast<std::uint16_t>(pub_.status & ~kCycleBits);
        }
        bool gate_edge = false;
        if (c_.on_gate_closed) {
          const auto closed = lines_->get(hal::Input::kGateClosed);
          gate_edge = closed && *closed && !gate_was_closed_;
          if (closed) gate_was_closed_ = *closed;
          if (gate_edge) log_capture_->info("hopper gate closed: measuring");
        }
        const bool due = (c_.period_s > 0 && std::chrono::steady_clock::now() >= next) || gate_edge;
        do_tare = tare_;
        do_measure = trigger_ || due;
        tare_ = trigger_ = false;
        if (due && !gate_edge) next += std::chrono::microseconds(static_cast<std::int64_t>(c_.period_s * 1e6));
        if (due && next < std::chrono::steady_clock::now()) next = std::chrono::steady_clock::now();
        measuring_ = do_tare || do_measure;
      }
      publish_status();
      if (g_stop) break;
      if (do_tare) cycle(true);
      if (do_measure) cycle(false);
      {
        std::lock_guard lk(mu_);
        measuring_ = false;
      }
      publish_status();
    }
  }

  Config c_;
  ThreadPool pool_;
  Watchdog wd_;
  std::unique_ptr<hal::Clock> clock_;
  std::unique_ptr<hal::CameraPair> camera_;
  std::unique_ptr<hal::Lines> lines_;
  std::unique_ptr<Measurer> measurer_;
  std::unique_ptr<CaptureCycle> capture_;
  std::unique_ptr<ModbusServer> server_;
  Published pub_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool trigger_ = false, tare_ = false, clear_ = false, measuring_ = false, gate_was_closed_ = false;
  std::shared_ptr<spdlog::logger> log_app_ = module_logger("app"), log_capture_ = module_logger("capture"),
                                  log_measure_ = module_logger("measure"), log_modbus_ = module_logger("modbus");
  int material_ = 1;
};

}  // namespace

void add_run_command(CLI::App& app, int& exit_code) {
  auto path = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("run", "the appliance: capture, measure, serve Modbus");
  c->add_option("--config", *path, "configuration file (JSON)")->required();
  c->callback([path, &exit_code] {
    Config cfg;
    try {
      cfg = load_config(*path);
    } catch (const core::Error& e) {
      spdlog::error("config: {}", e.what());
      exit_code = kExitConfig;
      return;
    }
    apply_log_levels(cfg);
    // SIGTERM / SIGINT end the loop cleanly (systemd stop, Ctrl-C).
    struct sigaction sa {};
    sa.sa_handler = [](int) { g_stop = true; };
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    try {
      Appliance a(cfg);
      exit_code = a.run();
    } catch (const core::Error& e) {
      spdlog::error("{}", e.what());
      exit_code = kExitHardware;
    }
  });
}

}  // namespace sw::app
