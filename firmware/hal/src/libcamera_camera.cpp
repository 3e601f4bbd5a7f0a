#include "libcamera_camera.hpp"

#include <fstream>

#include <libcamera/libcamera.h>
#include <libcamera/version.h>
#include <sys/mman.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <mutex>
#include <sstream>
#include <vector>

// Built against Debian 12's libcamera 0.0.3 (the laptop) and Debian 13's
// 0.4 (the box): the calls used here are the same in both.

namespace sw::hal {
namespace {

namespace lc = libcamera;

struct Mapped {
  void* addr = MAP_FAILED;
  std::size_t length = 0;
};

// How one camera's wait for its frame ended.
enum class Wait { kFrame, kTimeout, kCancelled, kFailed };

// One sensor: configured once, one request queued per trigger. Each
// completion is matched to the request it answers: a late completion of a
// request that timed out is not taken for the next frame, and a request in
// flight is never queued again. A timeout, a cancelled request or a failed
// frame is answered by restart(): the camera is stopped (which cancels
// whatever is still queued) and started afresh.
class Sensor {
 public:
  Sensor(std::shared_ptr<lc::Camera> cam, int width, int height) : cam_(std::move(cam)), width_(width), height_(height) {}
  ~Sensor() {
    if (started_) cam_->stop();
    for (auto& m : maps_)
      if (m.addr != MAP_FAILED) munmap(m.addr, m.length);
    requests_.clear();
    alloc_.reset();
    cam_->release();
  }
  Sensor(const Sensor&) = delete;
  Sensor& operator=(const Sensor&) = delete;

  bool open(std::int32_t exposure_us, float gain, std::string& error) {
    if (cam_->acquire() != 0) return fail(error, "cannot acquire camera " + cam_->id());
    if (!configure(error) || !make_requests(error)) return false;
    cam_->requestCompleted.connect(this, &Sensor::completed);
    // fixed exposure and gain: both cameras alike, every frame alike; sent
    // at start and with every request (libcamera 0.5.0-0.5.1 dropped the
    // start's controls on some pipelines)
    controls_.set(lc::controls::AeEnable, false);
    controls_.set(lc::controls::ExposureTime, exposure_us);
    controls_.set(lc::controls::AnalogueGain, gain);
    if (cam_->start(&controls_) != 0) return fail(error, "cannot start " + cam_->id());
    started_ = true;
    return true;
  }

  bool queue() {
    std::lock_guard lk(mu_);
    for (std::size_t k = 0; k < requests_.size(); ++k) {
      const std::size_t i = (next_ + k) % requests_.size();
      if (in_flight_[i]) continue;
      lc::Request* r = requests_[i].get();
      r->reuse(lc::Request::ReuseBuffers);
      r->controls().merge(controls_);
      done_ = false;
      current_ = i;
      next_ = (i + 1) % requests_.size();
      in_flight_[i] = cam_->queueRequest(r) == 0;
      return in_flight_[i];
    }
    return false;  // every request still in flight: the camera must be restarted
  }

  Wait wait(std::chrono::nanoseconds timeout, Frame& out) {
    std::unique_lock lk(mu_);
    if (!cv_.wait_for(lk, timeout, [this] { return done_; })) return Wait::kTimeout;
    lc::Request* r = requests_[current_].get();
    if (r->status() == lc::Request::RequestCancelled) return Wait::kCancelled;
    if (r->status() != lc::Request::RequestComplete) return Wait::kFailed;
    const lc::FrameBuffer* buf = r->buffers().begin()->second;
    const lc::FrameMetadata& md = buf->metadata();
    // A pipeline that fills the buffer's metadata says how the frame went
    // (FrameError, FrameCancelled; FrameStartup from 0.5.2 for the frames
    // after start). libcamera 0.4's virtual pipeline leaves it unfilled
    // (bytesused 0): there the request's status is all there is.
    const bool metadata = !md.planes().empty() && md.planes()[0].bytesused > 0;
    if (metadata && md.status != lc::FrameMetadata::FrameSuccess) return Wait::kFailed;
    copy_out(buf, out);
    const auto ts = r->metadata().get(lc::controls::SensorTimestamp);
    out.timestamp_ns = ts ? static_cast<std::int64_t>(*ts) : static_cast<std::int64_t>(md.timestamp);
    out.sequence = metadata ? md.sequence : ++frames_;
    return Wait::kFrame;
  }

  // Stopped (what is queued comes back cancelled) and started again.
  bool restart() {
    if (started_) cam_->stop();
    started_ = false;
    {
      std::lock_guard lk(mu_);
      std::fill(in_flight_.begin(), in_flight_.end(), false);
      done_ = false;
    }
    started_ = cam_->start(&controls_) == 0;
    return started_;
  }

  // Faults for the tests. stop_streaming: the camera stopped from here, as
  // the Raspberry Pi pipeline's own timeout stops it (it refuses requests
  // until a restart). drop_next: the next completion is not heard, as from
  // a camera that stopped answering.
  void stop_streaming() {
    if (started_) cam_->stop();
    started_ = false;
  }
  void drop_next() {
    std::lock_guard lk(mu_);
    drop_ = true;
  }

  [[nodiscard]] std::string id() const { return cam_->id(); }

 private:
  static bool fail(std::string& error, const std::string& why) {
    error = "libcamera: " + why;
    return false;
  }
  bool configure(std::string& error) {
    config_ = cam_->generateConfiguration({lc::StreamRole::Viewfinder});
    if (!config_) return fail(error, "camera " + cam_->id() + " offers no configuration");
    lc::StreamConfiguration& sc = config_->at(0);
    sc.pixelFormat = lc::formats::YUV420;  // the Y plane is the gray frame (NV12 where that is offered: the same plane)
    sc.size = {static_cast<unsigned>(width_), static_cast<unsigned>(height_)};
    sc.bufferCount = 2;
    if (config_->validate() == lc::CameraConfiguration::Invalid || cam_->configure(config_.get()) != 0)
      return fail(error, "camera " + cam_->id() + " refuses YUV420 " + std::to_string(width_) + "x" + std::to_string(height_));
    if (sc.size.width != static_cast<unsigned>(width_) || sc.size.height != static_cast<unsigned>(height_))
      return fail(error, "camera " + cam_->id() + " offers " + sc.size.toString() + ", not " + std::to_string(width_) +
                             "x" + std::to_string(height_));
    stride_ = sc.stride;
    stream_ = sc.stream();
    return true;
  }
  bool make_requests(std::string& error) {
    alloc_ = std::make_unique<lc::FrameBufferAllocator>(cam_);
    if (alloc_->allocate(stream_) < 0) return fail(error, "cannot allocate buffers for " + cam_->id());
    for (const auto& buf : alloc_->buffers(stream_)) {
      auto req = cam_->createRequest();
      if (!req || req->addBuffer(stream_, buf.get()) != 0) return fail(error, "cannot create a request for " + cam_->id());
      const auto& plane = buf->planes()[0];
      Mapped m;
      m.length = plane.offset + plane.length;
      m.addr = mmap(nullptr, m.length, PROT_READ, MAP_SHARED, plane.fd.get(), 0);
      if (m.addr == MAP_FAILED) return fail(error, "cannot map a buffer of " + cam_->id());
      maps_.push_back(m);
      requests_.push_back(std::move(req));
    }
    in_flight_.assign(requests_.size(), false);
    return true;
  }
  void copy_out(const lc::FrameBuffer* buf, Frame& out) const {
    const auto& plane = buf->planes()[0];
    const auto* base = static_cast<const std::uint8_t*>(maps_[current_].addr) + plane.offset;
    out.image.reset(width_, height_);
    for (int y = 0; y < height_; ++y)
      std::memcpy(out.image.row(y), base + static_cast<std::size_t>(y) * stride_, static_cast<std::size_t>(width_));
  }
  void completed(lc::Request* r) {
    {
      std::lock_guard lk(mu_);
      for (std::size_t i = 0; i < requests_.size(); ++i)
        if (requests_[i].get() == r) in_flight_[i] = false;
      if (r != requests_[current_].get()) return;  // a late answer to a request given up on
      if (drop_) {
        drop_ = false;
        return;
      }
      done_ = true;
    }
    cv_.notify_all();
  }
  std::shared_ptr<lc::Camera> cam_;
  int width_, height_;
  unsigned stride_ = 0;
  std::unique_ptr<lc::CameraConfiguration> config_;
  lc::Stream* stream_ = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> alloc_;
  std::vector<std::unique_ptr<lc::Request>> requests_;
  std::vector<bool> in_flight_;
  std::vector<Mapped> maps_;
  lc::ControlList controls_;
  std::size_t next_ = 0, current_ = 0;
  std::uint64_t frames_ = 0;  // completed frames: the sequence where the pipeline gives none
  bool started_ = false, done_ = false, drop_ = false;
  std::mutex mu_;
  std::condition_variable cv_;
};

// What a wait that did not bring a frame is called in the log.
const char* what(Wait w) {
  static const std::map<Wait, const char*> kWords = {
      {Wait::kFrame, "a frame"}, {Wait::kTimeout, "no frame in time"}, {Wait::kCancelled, "its request cancelled"},
      {Wait::kFailed, "a failed frame"}};
  return kWords.at(w);
}

class LibcameraPair final : public CameraPair {
 public:
  struct Faults {
    int stop_at = 0, drop_at = 0;  // the trigger (1, 2, ...) at which the left camera is stopped, its frame dropped
  };
  LibcameraPair(std::unique_ptr<lc::CameraManager> cm, std::unique_ptr<Sensor> l, std::unique_ptr<Sensor> r,
                Faults faults)
      : cm_(std::move(cm)), left_(std::move(l)), right_(std::move(r)), faults_(faults) {}
  ~LibcameraPair() override {
    left_.reset();
    right_.reset();
    cm_->stop();
  }
  // A camera that refuses the request (stopped, or every request still in
  // flight) is restarted with its partner, and asked once more.
  bool arm() override {
    ++armed_;
    if (armed_ == faults_.stop_at) left_->stop_streaming();
    if (armed_ == faults_.drop_at) left_->drop_next();
    if (left_->queue() && right_->queue()) return true;
    restart("a camera refused a request");
    return left_->queue() && right_->queue();
  }
  // Both frames, or neither: after any failure both cameras are restarted,
  // so that the next pair is two fresh frames of one trigger.
  CaptureResult wait_pair(std::int64_t timeout_ns, FramePair& out) override {
    const auto t = std::chrono::nanoseconds(timeout_ns);
    const Wait l = left_->wait(t, out.left);
    const Wait r = l == Wait::kFrame ? right_->wait(t, out.right) : Wait::kFrame;
    if (l == Wait::kFrame && r == Wait::kFrame) return CaptureResult::kOk;
    restart((l != Wait::kFrame ? left_ : right_)->id() + ": " + what(l != Wait::kFrame ? l : r));
    return l == Wait::kTimeout || r == Wait::kTimeout ? CaptureResult::kTimeout : CaptureResult::kFailed;
  }
  [[nodiscard]] std::string describe() const override { return "libcamera:" + left_->id() + "," + right_->id(); }

 private:
  void restart(const std::string& why) {
    ++restarts_;
    const bool again = left_->restart() && right_->restart();
    std::fprintf(stderr, "libcamera: %s; both cameras restarted%s (%llu restarts)\n", why.c_str(),
                 again ? "" : ", and one did not start", static_cast<unsigned long long>(restarts_));
  }

  std::unique_ptr<lc::CameraManager> cm_;
  std::unique_ptr<Sensor> left_, right_;
  Faults faults_;
  int armed_ = 0;
  std::uint64_t restarts_ = 0;
};

}  // namespace

namespace {
// The sensors expose on the trigger only in the driver's trigger mode;
// otherwise they free-run and every pair is two unrelated moments. Empty:
// in trigger mode; else why not.
std::string trigger_mode_problem(const std::string& path) {
  std::ifstream in(path);
  std::string v;
  if (!in || !(in >> v))
    return "cannot read " + path + " (is the imx296 module loaded?)";
  if (v != "1")
    return path + " is " + v + ", not 1: the sensors would free-run and ignore the trigger "
           "(/usr/lib/modprobe.d/stereoweigh-imx296.conf sets it at boot: reboot, or echo 1 > it)";
  return {};
}
}  // namespace

namespace {

// "A,B[:exposure_us=N,gain=G,width=W,height=H,trigger_mode_file=PATH,fault_stop_at=N,fault_drop_at=N]"
struct Options {
  std::string left, right;
  int exposure_us = 2000, width = 1456, height = 1088;
  float gain = 1.0f;
  std::string trigger_mode_file = kTriggerModeFile;
  LibcameraPair::Faults faults;  // a test's faults (0: none)
};

// The options after the ids; false and `error` for an unknown one.
bool parse_options(const std::string& text, Options& o, std::string& error) {
  using Set = std::function<void(Options&, const std::string&)>;
  static const std::map<std::string, Set> kKeys = {
      {"exposure_us", [](Options& x, const std::string& v) { x.exposure_us = std::stoi(v); }},
      {"gain", [](Options& x, const std::string& v) { x.gain = std::stof(v); }},
      {"width", [](Options& x, const std::string& v) { x.width = std::stoi(v); }},
      {"height", [](Options& x, const std::string& v) { x.height = std::stoi(v); }},
      {"trigger_mode_file", [](Options& x, const std::string& v) { x.trigger_mode_file = v; }},
      {"fault_stop_at", [](Options& x, const std::string& v) { x.faults.stop_at = std::stoi(v); }},
      {"fault_drop_at", [](Options& x, const std::string& v) { x.faults.drop_at = std::stoi(v); }}};
  std::stringstream ss(text);
  for (std::string kv; std::getline(ss, kv, ',');) {
    const auto eq = kv.find('=');
    const auto key = kKeys.find(kv.substr(0, eq));
    if (key == kKeys.end()) {
      error = "libcamera spec: unknown option '" + kv.substr(0, eq) + "'";
      return false;
    }
    try {
      key->second(o, eq == std::string::npos ? "" : kv.substr(eq + 1));
    } catch (const std::exception&) {
      error = "libcamera spec: '" + kv + "' is not a number";
      return false;
    }
  }
  return true;
}

bool parse_spec(const std::string& spec, Options& o, std::string& error) {
  const auto colon = spec.find(':');
  const std::string ids = spec.substr(0, colon);
  const auto comma = ids.find(',');
  if (comma == std::string::npos) {
    error = "libcamera spec must name two cameras: libcamera:A,B";
    return false;
  }
  o.left = ids.substr(0, comma);
  o.right = ids.substr(comma + 1);
  if (o.left == o.right) {
    error = "libcamera spec names camera '" + o.left + "' for both sides";
    return false;
  }
  return colon == std::string::npos || parse_options(spec.substr(colon + 1), o, error);
}

// A camera by its index in libcamera's list or by its id.
std::shared_ptr<lc::Camera> pick(lc::CameraManager& cm, const std::string& s) {
  const auto cams = cm.cameras();
  if (!s.empty() && s.find_first_not_of("0123456789") == std::string::npos) {
    const auto i = std::stoul(s);
    return i < cams.size() ? cams[i] : nullptr;
  }
  return cm.get(s);
}

}  // namespace

std::unique_ptr<CameraPair> make_libcamera_pair(const std::string& spec, std::string& error) {
  Options o;
  if (!parse_spec(spec, o, error)) return nullptr;
  if (const std::string why = trigger_mode_problem(o.trigger_mode_file); !why.empty()) {
    error = "libcamera: " + why;
    return nullptr;
  }
  auto cm = std::make_unique<lc::CameraManager>();
  if (cm->start() != 0) {
    error = "libcamera: the camera manager did not start";
    return nullptr;
  }
  auto a = pick(*cm, o.left), b = pick(*cm, o.right);
  if (!a || !b || a == b) {
    error = !a || !b ? "libcamera: camera '" + (a ? o.right : o.left) + "' not found (" +
                           std::to_string(cm->cameras().size()) + " cameras present)"
                     : "libcamera: '" + o.left + "' and '" + o.right + "' are the same camera";
    cm->stop();
    return nullptr;
  }
  auto l = std::make_unique<Sensor>(a, o.width, o.height), r = std::make_unique<Sensor>(b, o.width, o.height);
  if (!l->open(o.exposure_us, o.gain, error) || !r->open(o.exposure_us, o.gain, error)) {
    l.reset();
    r.reset();
    cm->stop();
    return nullptr;
  }
  return std::make_unique<LibcameraPair>(std::move(cm), std::move(l), std::move(r), o.faults);
}

}  // namespace sw::hal
