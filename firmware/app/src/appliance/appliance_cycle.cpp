// The measuring cycle (loop thread): capture, then a tare or a measurement,
// its faults counted, its figures published; the previous good result
// stays in force when a cycle fails.
#include <limits>

#include "param_schema_decl.hpp"

#include "appliance/appliance.hpp"
#include "appliance/params_apply.hpp"
#include "sw/core/error.hpp"
#include "sw/hal/system_health.hpp"

namespace sw::app {
namespace mm = modbus_map;

// Loop thread only: pub_ is the loop's; published_ the copy others read.
void Appliance::publish_status() {
  const Identity id = keeper_.identity();
  std::lock_guard lk(mu_);
  std::uint16_t s = pub_.status & static_cast<std::uint16_t>(~(mm::kStatus_measuring | mm::kStatus_tare_missing |
                                                               mm::kStatus_sealed | mm::kStatus_params_trial |
                                                               mm::kStatus_audit_trail_broken));
  if (measuring_) s |= mm::kStatus_measuring;
  if (!measurer_->has_tare()) s |= mm::kStatus_tare_missing;
  if (id.sealed) s |= mm::kStatus_sealed;
  if (id.set_state == "trial") s |= mm::kStatus_params_trial;
  if (id.audit_trail_broken) s |= mm::kStatus_audit_trail_broken;
  pub_.status = s;
  pub_.param_generation = static_cast<std::uint32_t>(id.generation);
  pub_.param_checksum = static_cast<std::uint32_t>(id.set_sha256[0]) << 24 | static_cast<std::uint32_t>(id.set_sha256[1]) << 16 |
                        static_cast<std::uint32_t>(id.set_sha256[2]) << 8 | id.set_sha256[3];
  pub_.audit_counter = static_cast<std::uint32_t>(id.audit_counter);
  pub_.density_kg_m3 = static_cast<std::uint16_t>(std::lround(set_.f64(density_key(material_))));
  published_ = pub_;
  server_->publish(pub_);
}

void Appliance::set_fault(std::uint16_t code, std::uint16_t bit, std::uint32_t* counter) {
  if (counter) ++*counter;
  log_capture_->warn("fault {}", code);
  pub_.fault_code = code;
  pub_.status = static_cast<std::uint16_t>((pub_.status & ~kCycleBits) | bit | mm::kStatus_fault);
}

void Appliance::count_camera_fault(bool fault) {
  camera_faults_in_a_row_ = fault ? camera_faults_in_a_row_ + 1 : 0;
  if (camera_faults_in_a_row_ < kCameraFaultsToExit) return;
  log_capture_->error("no frame in {} captures in a row: ending the process for a fresh start", camera_faults_in_a_row_);
  exit_code_ = kExitCamera;
  g_stop = true;
  cv_.notify_all();
}

void Appliance::cycle(bool take_tare) {
  const auto t_capture = std::chrono::system_clock::now();
  CaptureOutcome o = capture_->capture();
  count_camera_fault(o.fault == CaptureFault::kTimeout || o.fault == CaptureFault::kLines);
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
      tare_cycle(o);
    } else if (!measurer_->has_tare()) {
      pub_.fault_code = mm::kFault_tare_missing;
      pub_.status |= mm::kStatus_fault;
    } else {
      measure_cycle(o, t_capture);
    }
  } catch (const core::Error& e) {
    log_measure_->warn("measurement refused: {}", e.what());
    set_fault(mm::kFault_measure_refused, mm::kStatus_low_quality, &pub_.count_measure_failed);
  }
}

void Appliance::tare_cycle(CaptureOutcome& o) {
  Measurer::TareCandidate c = measurer_->propose_tare(o.pair.left.image, o.pair.right.image);
  std::string figures;
  if (const std::string why = judge_zero(c, "modbus", &figures); !why.empty()) {
    log_measure_->warn("tare refused: {}", why);
    set_fault(mm::kFault_zero_out_of_range, 0, nullptr);
    return;
  }
  measurer_->adopt_tare(std::move(c));
  note_tare();
  pub_.status = static_cast<std::uint16_t>(pub_.status & ~kCycleBits);
  pub_.fault_code = 0;
  try {
    tare_sha_.clear();  // until stored
    tare_sha_ = keeper_.store_tare(measurer_->tare(), &measurer_->tare_image(), "modbus", figures).s(service::key::kTareSha256);
    log_measure_->info("tare taken and stored");
  } catch (const std::exception& e) {
    log_measure_->warn("tare taken but not stored (lost at the next restart): {}", e.what());
  }
}

// The field's health beside the result: the view's sharpness, the pair's
// exposure, the board's temperature and throttling, the clock.
void Appliance::publish_health(const Measurement& m) {
  constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();
  const auto bit = [this](std::uint16_t b, bool on) {
    pub_.status = static_cast<std::uint16_t>(on ? pub_.status | b : pub_.status & ~b);
  };
  pub_.sharpness = m.view.known ? static_cast<float>(m.view.ratio) : kUnknown;
  bit(mm::kStatus_window_dirty, m.view.dirty);
  if (m.view.dirty) log_measure_->warn("window dirty: the view's sharpness is {:.2f} of the tare's", m.view.ratio);
  pub_.saturated_fraction = static_cast<float>(m.exposure.saturated);
  pub_.dark_fraction = static_cast<float>(m.exposure.dark);
  const hal::SystemHealth h = hal::read_system_health();
  pub_.soc_temp_c = h.soc_temp_c ? static_cast<float>(*h.soc_temp_c) : kUnknown;
  pub_.throttled = h.throttled.value_or(0xFFFFFFFFu);
  bit(mm::kStatus_clock_unsynced, !h.clock_synchronised.value_or(true));
}

void Appliance::measure_cycle(CaptureOutcome& o, std::chrono::system_clock::time_point t_capture) {
  const core::Material material = material_of(set_, material_);
  Measurement m = measurer_->measure(o.pair.left.image, o.pair.right.image, material);
  ++pub_.seq;
  ++pub_.measurements_total;
  pub_.capture_time_ms = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(t_capture.time_since_epoch()).count());
  pub_.volume_m3 = static_cast<float>(m.volume.volume_m3);
  pub_.mass_kg = static_cast<float>(m.mass.mass_kg);
  pub_.level_m = static_cast<float>(m.volume.max_height_m);
  pub_.quality = static_cast<float>(m.volume.valid_fraction);
  pub_.material_index = static_cast<std::uint16_t>(material_);
  pub_.volume_u_m3 = static_cast<float>(m.volume.volume_u_m3);
  pub_.mass_u_kg = static_cast<float>(m.volume.volume_u_m3 * material.density_kg_m3);
  pub_.inconsistency = static_cast<std::uint16_t>(m.volume.inconsistent);
  publish_health(m);
  {
    std::lock_guard lk(mu_);
    view_m3_ = m.volume.volume_m3;  // what command 2 is judged by while sealed
  }
  if (m.volume.valid()) {
    pub_.fault_code = 0;
    pub_.status = static_cast<std::uint16_t>((pub_.status & ~kCycleBits & ~mm::kStatus_valid) | mm::kStatus_valid);
    good_cycle_ = true;
  } else {  // figures published, never as valid
    const auto reasons = core::reason_names(m.volume.inconsistent);
    std::string why;
    for (const auto& r : reasons) why += (why.empty() ? "" : ", ") + r;
    log_measure_->warn("measurement inconsistent: {}", why);
    set_fault(mm::kFault_inconsistent, mm::kStatus_inconsistent, &pub_.count_inconsistent);
    pub_.status = static_cast<std::uint16_t>(pub_.status & ~mm::kStatus_valid);
  }
  std::lock_guard pk(pic_mu_);
  pic_ = std::make_unique<Pictures>(Pictures{std::move(o.pair.left.image), std::move(o.pair.right.image), std::move(m)});
  pic_seq_ = pub_.seq;
  png_cache_.clear();
}

}  // namespace sw::app
