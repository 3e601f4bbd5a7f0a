// Replay camera pair: serves a scene folder's load/ pair as if two
// triggered sensors had exposed it. Faults are injected at run time through
// DIR/faults.json, re-read at every capture (absent = no fault):
//   {"timeout": true, "skew_us": 500, "black": true, "frozen": true, "delay_ms": 3000}
// so a test can inject a fault, watch the daemon report it, remove the file
// and watch it recover. A recorded sequence, DIR/sequence/left_*.png and
// right_*.png (sorted by name), is served one pair per capture in turn
// instead of the load pair (calibration views shown to a live box).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <vector>
#include <fstream>

#include "sw/core/image/png_io.hpp"
#include "sw/hal/camera.hpp"
#if SW_HAVE_LIBCAMERA
#include "libcamera_camera.hpp"
#endif

namespace sw::hal {
namespace {

namespace fs = std::filesystem;

struct Faults {
  bool timeout = false, black = false, frozen = false;
  std::int64_t skew_ns = 0, delay_ns = 0;
};

Faults read_faults(const fs::path& p) {
  Faults f;
  std::ifstream in(p);
  if (!in) return f;
  try {
    const auto j = nlohmann::json::parse(in);
    f.timeout = j.value("timeout", false);
    f.black = j.value("black", false);
    f.frozen = j.value("frozen", false);
    f.skew_ns = static_cast<std::int64_t>(j.value("skew_us", 0.0) * 1000.0);
    f.delay_ns = static_cast<std::int64_t>(j.value("delay_ms", 0.0) * 1e6);
  } catch (const std::exception&) {
    // a half-written file reads as "no fault" this time and is read again next time
  }
  return f;
}

class ReplayCamera final : public CameraPair {
 public:
  ReplayCamera(fs::path dir, Clock& clock, core::Gray8 l, core::Gray8 r)
      : dir_(std::move(dir)), clock_(clock), left_(std::move(l)), right_(std::move(r)) {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir_ / "sequence", ec)) {
      const std::string n = e.path().filename().string();
      if (n.rfind("left_", 0) == 0 && e.path().extension() == ".png") sequence_files_.push_back(n.substr(5));
    }
    std::sort(sequence_files_.begin(), sequence_files_.end());
  }

  bool arm() override { return true; }

  CaptureResult wait_pair(std::int64_t timeout_ns, FramePair& out) override {
    const Faults f = read_faults(dir_ / "faults.json");
    if (f.delay_ns > 0) clock_.sleep_ns(f.delay_ns);  // a slow (stalled) camera
    if (f.timeout) {
      clock_.sleep_ns(timeout_ns);
      return CaptureResult::kTimeout;
    }
    if (!f.frozen) ++sequence_;
    if (!sequence_files_.empty() && !f.frozen) {
      const std::string& k = sequence_files_[next_++ % sequence_files_.size()];
      try {
        left_ = core::read_png_gray((dir_ / "sequence" / ("left_" + k)).string());
        right_ = core::read_png_gray((dir_ / "sequence" / ("right_" + k)).string());
      } catch (const std::exception&) {
        return CaptureResult::kTimeout;  // a missing file: the camera gave nothing
      }
    }
    const std::int64_t t = clock_.now_ns();
    out.left = {copy(left_, f.black), t, sequence_};
    out.right = {copy(right_, f.black), t + f.skew_ns, sequence_};
    return CaptureResult::kOk;
  }

  [[nodiscard]] std::string describe() const override { return "replay:" + dir_.string(); }

 private:
  static core::Gray8 copy(const core::Gray8& src, bool black) {
    core::Gray8 g(src.width(), src.height());
    for (int y = 0; y < src.height(); ++y)
      for (int x = 0; x < src.width(); ++x) g.at(x, y) = black ? std::uint8_t{3} : src.at(x, y);
    return g;
  }
  fs::path dir_;
  Clock& clock_;
  core::Gray8 left_, right_;
  std::uint64_t sequence_ = 0;
  std::vector<std::string> sequence_files_;  // suffixes after "left_"
  std::size_t next_ = 0;
};

}  // namespace

std::unique_ptr<CameraPair> make_camera(const std::string& spec, Clock& clock, std::string& error) {
  const std::string kReplay = "replay:";
  if (spec.rfind(kReplay, 0) == 0) {
    const fs::path dir = spec.substr(kReplay.size());
    try {
      auto l = core::read_png_gray((dir / "load" / "left.png").string());
      auto r = core::read_png_gray((dir / "load" / "right.png").string());
      return std::make_unique<ReplayCamera>(dir, clock, std::move(l), std::move(r));
    } catch (const std::exception& e) {
      error = std::string("replay camera: ") + e.what();
      return nullptr;
    }
  }
  const std::string kLibcamera = "libcamera:";
  if (spec.rfind(kLibcamera, 0) == 0) {
#if SW_HAVE_LIBCAMERA
    return make_libcamera_pair(spec.substr(kLibcamera.size()), error);
#else
    error = "this build has no libcamera backend";
    return nullptr;
#endif
  }
  error = "unknown camera backend '" + spec + "' (known: replay:DIR, libcamera:A,B)";
  return nullptr;
}

}  // namespace sw::hal
