#pragma once
// The appliance: capture, measure, publish; on a period and on Modbus
// commands, one measurement at a time, faults counted and reported, the
// previous good result kept in force.
//
// Threads (docs/architecture.md): the loop thread owns the camera, the
// lines, the measurer and the set in force and runs every capture; the
// Modbus thread calls on_write; the service port's thread calls the
// ApplianceHooks. mu_ guards what those threads share with the loop (the
// flags, the pending set, the queued jobs, the published copy); pic_mu_
// the pictures of the last measurement and the last raw capture. A hook
// that captures runs on the loop (on_loop); none holds mu_ across a
// capture.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "appliance/capture.hpp"
#include "appliance/logging.hpp"
#include "appliance/measurer.hpp"
#include "appliance/run_config.hpp"
#include "appliance/thread_pool.hpp"
#include "appliance/watchdog.hpp"
#include "modbus/modbus_server.hpp"
#include "modbus_map.hpp"
#include "service_port/pictures.hpp"
#include "service_port/service_handlers.hpp"
#include "service_port/service_server.hpp"
#include "service_port/settings_keeper.hpp"
#include "sw/hal/camera.hpp"
#include "sw/hal/lines.hpp"

namespace sw::app {

// Set by SIGTERM / SIGINT and by a restart request: the loop ends.
inline std::atomic<bool> g_stop{false};

class Appliance : public ApplianceHooks {
 public:
  explicit Appliance(const Config& c);
  // Opens the backends, the store and the ports, runs the loop until
  // g_stop; returns the exit code (run_config.hpp).
  int run();

  // ApplianceHooks (service port thread; appliance_hooks.cpp)
  bool trigger() override;
  Result last_result() override;
  std::uint32_t uptime_s() override;
  std::string image_png(service::decl::ImageKind kind, std::uint32_t* seq) override;
  std::string selftest(bool* ok) override;
  TareReport take_tare(int count) override;
  SphereReport check_sphere() override;
  CaptureReport capture_raw() override;
  void reboot() override;

 private:
  // The status bits a cycle sets and the next good cycle (or command 3) clears.
  static constexpr std::uint16_t kCycleBits =
      modbus_map::kStatus_fault | modbus_map::kStatus_camera_timeout | modbus_map::kStatus_sync_skew |
      modbus_map::kStatus_dark_frame | modbus_map::kStatus_frozen_frame | modbus_map::kStatus_low_quality |
      modbus_map::kStatus_inconsistent;

  int fail(int code, const std::string& why);
  int open_ports();                    // Modbus TCP and RTU, the service port
  void build_measurer();
  void apply_pending();
  // Modbus threads (appliance_modbus.cpp): validate every register of a
  // write, then queue or commit them all, and answer.
  int on_write(int address, const std::vector<std::uint16_t>& values);
  int check_register(int address, std::uint16_t v, bool sealed, std::string* why) const;  // under mu_
  void take_register(int address, std::uint16_t v);        // under mu_
  int write_density(std::uint16_t v);
  // Loop thread (appliance_cycle.cpp).
  void publish_status();
  void set_fault(std::uint16_t code, std::uint16_t bit, std::uint32_t* counter);
  void count_camera_fault(bool fault);
  void publish_health(const Measurement& m);
  void cycle(bool take_tare);
  // The tare the set in force names, into the measurer: its stored map, or
  // for replay and demos the configuration's tare pair.
  void load_tare_image();
  void load_tare();
  void tare_cycle(CaptureOutcome& o);
  void measure_cycle(CaptureOutcome& o, std::chrono::system_clock::time_point t_capture);
  void clear_faults();
  // Zero setting while sealed (appliance_zero.cpp). Loop thread: a tare came
  // into force, or a set that may change the range; the verdict on a new
  // tare (empty: taken; else why not, logged as a refusal from `source`).
  void note_tare();
  void note_range();
  std::string judge_zero(const Measurer::TareCandidate& c, const std::string& source, std::string* accepted);
  // Modbus thread, under mu_: command 2 against the last measurement.
  [[nodiscard]] bool view_beyond_zero_range(std::string* why) const;
  // Any thread: a refusal into the event log (rate limited by the keeper);
  // a log that cannot be written is reported here, the refusal stands.
  void log_refusal(const std::string& type, const std::string& source, const std::string& why) noexcept;
  struct Work {
    bool tare = false, measure = false;
    std::deque<std::function<void()>> jobs;
  };
  Work wait_for_work(std::chrono::steady_clock::time_point& next);
  void loop();

  Config c_;
  ThreadPool pool_;
  Watchdog wd_;
  SettingsKeeper keeper_;
  ServiceServer service_;
  service::ParamSet set_;                     // the set in force (loop thread)
  std::optional<service::ParamSet> pending_;  // under mu_
  std::deque<std::function<void()>> jobs_;    // under mu_: run by the loop between cycles
  std::unique_ptr<hal::Clock> clock_;
  std::unique_ptr<hal::CameraPair> camera_;
  std::unique_ptr<hal::Lines> lines_;
  std::unique_ptr<Measurer> measurer_;
  std::unique_ptr<CaptureCycle> capture_;
  std::unique_ptr<ModbusServer> server_;
  Published pub_, published_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool trigger_ = false, tare_ = false, clear_ = false, measuring_ = false, gate_was_closed_ = false;
  bool good_cycle_ = false;
  std::shared_ptr<spdlog::logger> log_app_ = module_logger("app"), log_capture_ = module_logger("capture"),
                                  log_measure_ = module_logger("measure"), log_modbus_ = module_logger("modbus");
  int material_ = 1;
  std::string tare_sha_;           // loop: the stored tare the measurer holds ("": none stored)
  double working_m3_ = 0;          // loop: the working volume of the tare in force
  double zero_range_m3_ = 0;       // under mu_: +- this about the tare in force; 0 with no tare
  std::optional<double> view_m3_;  // under mu_: the volume at the last measurement against the tare in force
  int exit_code_ = 0;
  int camera_faults_in_a_row_ = 0;  // captures without a frame (timeout, line fault) since the last pair
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  std::mutex pic_mu_;
  std::unique_ptr<Pictures> pic_;
  std::uint32_t pic_seq_ = 0;
  core::Gray8 cap_l_, cap_r_;  // the last raw capture (under pic_mu_)
  std::uint32_t cap_seq_ = 0;
  std::map<service::decl::ImageKind, std::string> png_cache_;  // encoded on request, cleared by a new picture
};

}  // namespace sw::app
