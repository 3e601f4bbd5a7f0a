#include "libcamera_camera.hpp"

#include <fstream>

#include <libcamera/libcamera.h>
#include <libcamera/version.h>
#include <sys/mman.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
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

// One sensor: configured once, one request in flight per trigger.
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

  bool open(std::int32_t exposure_us, float gain, std::string& error) {
    if (cam_->acquire() != 0) return fail(error, "cannot acquire camera " + cam_->id());
    config_ = cam_->generateConfiguration({lc::StreamRole::Viewfinder});
    if (!config_) return fail(error, "camera " + cam_->id() + " offers no configuration");
    lc::StreamConfiguration& sc = config_->at(0);
    sc.pixelFormat = lc::formats::YUV420;  // the Y plane is the gray frame
    sc.size = {static_cast<unsigned>(width_), static_cast<unsigned>(height_)};
    sc.bufferCount = 2;
    if (config_->validate() == lc::CameraConfiguration::Invalid || cam_->configure(config_.get()) != 0)
      return fail(error, "camera " + cam_->id() + " refuses YUV420 " + std::to_string(width_) + "x" + std::to_string(height_));
    stride_ = sc.stride;
    width_ = static_cast<int>(sc.size.width);
    height_ = static_cast<int>(sc.size.height);
    stream_ = sc.stream();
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
    cam_->requestCompleted.connect(this, &Sensor::completed);
    lc::ControlList controls;
    controls.set(lc::controls::AeEnable, false);  // fixed exposure and gain: both cameras alike, every frame alike
    controls.set(lc::controls::ExposureTime, exposure_us);
    controls.set(lc::controls::AnalogueGain, gain);
    if (cam_->start(&controls) != 0) return fail(error, "cannot start " + cam_->id());
    started_ = true;
    return true;
  }

  bool queue() {
    std::lock_guard lk(mu_);
    done_ = false;
    lc::Request* r = requests_[next_].get();
    r->reuse(lc::Request::ReuseBuffers);
    current_ = next_;
    next_ = (next_ + 1) % requests_.size();
    return cam_->queueRequest(r) == 0;
  }

  bool wait(std::chrono::nanoseconds timeout, Frame& out) {
    std::unique_lock lk(mu_);
    if (!cv_.wait_for(lk, timeout, [this] { return done_; })) return false;
    lc::Request* r = requests_[current_].get();
    if (r->status() != lc::Request::RequestComplete) return false;
    const lc::FrameBuffer* buf = r->buffers().begin()->second;
    const auto& plane = buf->planes()[0];
    const auto* base = static_cast<const std::uint8_t*>(maps_[current_].addr) + plane.offset;
    out.image.reset(width_, height_);
    for (int y = 0; y < height_; ++y) std::memcpy(out.image.row(y), base + static_cast<std::size_t>(y) * stride_, static_cast<std::size_t>(width_));
    const auto ts = r->metadata().get(lc::controls::SensorTimestamp);
    out.timestamp_ns = ts ? static_cast<std::int64_t>(*ts) : static_cast<std::int64_t>(buf->metadata().timestamp);
    out.sequence = buf->metadata().sequence;
    return true;
  }

  [[nodiscard]] std::string id() const { return cam_->id(); }

 private:
  static bool fail(std::string& error, const std::string& why) {
    error = "libcamera: " + why;
    return false;
  }
  void completed(lc::Request*) {
    {
      std::lock_guard lk(mu_);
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
  std::vector<Mapped> maps_;
  std::size_t next_ = 0, current_ = 0;
  bool started_ = false, done_ = false;
  std::mutex mu_;
  std::condition_variable cv_;
};

class LibcameraPair final : public CameraPair {
 public:
  LibcameraPair(std::unique_ptr<lc::CameraManager> cm, std::unique_ptr<Sensor> l, std::unique_ptr<Sensor> r)
      : cm_(std::move(cm)), left_(std::move(l)), right_(std::move(r)) {}
  ~LibcameraPair() override {
    left_.reset();
    right_.reset();
    cm_->stop();
  }
  bool arm() override { return left_->queue() && right_->queue(); }
  CaptureResult wait_pair(std::int64_t timeout_ns, FramePair& out) override {
    const auto t = std::chrono::nanoseconds(timeout_ns);
    return left_->wait(t, out.left) && right_->wait(t, out.right) ? CaptureResult::kOk : CaptureResult::kTimeout;
  }
  [[nodiscard]] std::string describe() const override { return "libcamera:" + left_->id() + "," + right_->id(); }

 private:
  std::unique_ptr<lc::CameraManager> cm_;
  std::unique_ptr<Sensor> left_, right_;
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

std::unique_ptr<CameraPair> make_libcamera_pair(const std::string& spec, std::string& error) {
  // "A,B[:exposure_us=N,gain=G,width=W,height=H,trigger_mode_file=PATH]"
  const auto colon = spec.find(':');
  const std::string ids = spec.substr(0, colon);
  int exposure_us = 2000, width = 1456, height = 1088;
  float gain = 1.0f;
  std::string trigger_mode_file = kTriggerModeFile;
  if (colon != std::string::npos) {
    std::stringstream ss(spec.substr(colon + 1));
    for (std::string kv; std::getline(ss, kv, ',');) {
      const auto eq = kv.find('=');
      const std::string k = kv.substr(0, eq), v = eq == std::string::npos ? "" : kv.substr(eq + 1);
      if (k == "exposure_us") exposure_us = std::stoi(v);
      else if (k == "gain") gain = std::stof(v);
      else if (k == "width") width = std::stoi(v);
      else if (k == "height") height = std::stoi(v);
      else if (k == "trigger_mode_file") trigger_mode_file = v;
      else {
        error = "libcamera spec: unknown option '" + k + "'";
        return nullptr;
      }
    }
  }
  const auto comma = ids.find(',');
  if (comma == std::string::npos) {
    error = "libcamera spec must name two cameras: libcamera:A,B";
    return nullptr;
  }
  if (const std::string why = trigger_mode_problem(trigger_mode_file); !why.empty()) {
    error = "libcamera: " + why;
    return nullptr;
  }
  auto cm = std::make_unique<lc::CameraManager>();
  if (cm->start() != 0) {
    error = "libcamera: the camera manager did not start";
    return nullptr;
  }
  auto pick = [&](const std::string& s) -> std::shared_ptr<lc::Camera> {
    const auto cams = cm->cameras();
    if (!s.empty() && s.find_first_not_of("0123456789") == std::string::npos) {
      const auto i = std::stoul(s);
      return i < cams.size() ? cams[i] : nullptr;
    }
    return cm->get(s);
  };
  auto a = pick(ids.substr(0, comma)), b = pick(ids.substr(comma + 1));
  if (!a || !b) {
    error = "libcamera: camera '" + (a ? ids.substr(comma + 1) : ids.substr(0, comma)) + "' not found (" +
            std::to_string(cm->cameras().size()) + " cameras present)";
    cm->stop();
    return nullptr;
  }
  auto l = std::make_unique<Sensor>(a, width, height), r = std::make_unique<Sensor>(b, width, height);
  if (!l->open(exposure_us, gain, error) || !r->open(exposure_us, gain, error)) {
    l.reset();
    r.reset();
    cm->stop();
    return nullptr;
  }
  return std::make_unique<LibcameraPair>(std::move(cm), std::move(l), std::move(r));
}

}  // namespace sw::hal
