#include <gpiod.h>

#include <filesystem>
#include <map>

#include "gpiod_lines.hpp"

// libgpiod v2 (Debian 13 and Raspberry Pi OS trixie ship 2.2): one request
// per line, levels as driven (no ACTIVE_LOW setting: the polarity is
// WiredLines', so a test's fake sees what the chip sees). The chip is named
// by its label (Pi 5: "pinctrl-rp1"; CM4 and Pi 4: "pinctrl-bcm2711"), its
// kernel name ("gpiochip0") or its path: on a Pi 5 the header's chip is not
// always gpiochip0, its label is fixed.

namespace sw::hal {
namespace {

constexpr const char* kConsumer = "stereoweighd";

// Owners of libgpiod's objects.
struct SettingsFree {
  void operator()(gpiod_line_settings* s) const { gpiod_line_settings_free(s); }
};
struct LineConfigFree {
  void operator()(gpiod_line_config* c) const { gpiod_line_config_free(c); }
};
struct RequestConfigFree {
  void operator()(gpiod_request_config* c) const { gpiod_request_config_free(c); }
};
struct ChipInfoFree {
  void operator()(gpiod_chip_info* i) const { gpiod_chip_info_free(i); }
};

// The chip whose path, kernel name or label is `name`; nullptr when none is.
gpiod_chip* open_chip(const std::string& name) {
  if (name.starts_with("/dev/")) return gpiod_chip_open(name.c_str());
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/dev", ec)) {
    const std::string path = entry.path().string();
    if (!entry.path().filename().string().starts_with("gpiochip") || !gpiod_is_gpiochip_device(path.c_str())) continue;
    gpiod_chip* chip = gpiod_chip_open(path.c_str());
    if (!chip) continue;
    const std::unique_ptr<gpiod_chip_info, ChipInfoFree> info(gpiod_chip_get_info(chip));
    if (info && (name == gpiod_chip_info_get_name(info.get()) || name == gpiod_chip_info_get_label(info.get())))
      return chip;
    gpiod_chip_close(chip);
  }
  return nullptr;
}

class GpiodDriver final : public LineDriver {
 public:
  GpiodDriver(gpiod_chip* chip, std::string name) : chip_(chip), name_(std::move(name)) {}
  ~GpiodDriver() override {
    for (auto& [offset, request] : requests_) gpiod_line_request_release(request);
    gpiod_chip_close(chip_);
  }
  GpiodDriver(const GpiodDriver&) = delete;
  GpiodDriver& operator=(const GpiodDriver&) = delete;

  bool request_output(unsigned offset, bool high) override {
    const std::unique_ptr<gpiod_line_settings, SettingsFree> s(gpiod_line_settings_new());
    if (!s || gpiod_line_settings_set_direction(s.get(), GPIOD_LINE_DIRECTION_OUTPUT) != 0 ||
        gpiod_line_settings_set_output_value(s.get(), high ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE) != 0)
      return false;
    return claim(offset, s.get());
  }
  bool request_input(unsigned offset, Bias bias) override {
    static const std::map<Bias, gpiod_line_bias> kBias = {{Bias::kAsIs, GPIOD_LINE_BIAS_AS_IS},
                                                          {Bias::kPullUp, GPIOD_LINE_BIAS_PULL_UP},
                                                          {Bias::kPullDown, GPIOD_LINE_BIAS_PULL_DOWN}};
    const std::unique_ptr<gpiod_line_settings, SettingsFree> s(gpiod_line_settings_new());
    if (!s || gpiod_line_settings_set_direction(s.get(), GPIOD_LINE_DIRECTION_INPUT) != 0 ||
        gpiod_line_settings_set_bias(s.get(), kBias.at(bias)) != 0)
      return false;
    return claim(offset, s.get());
  }
  bool drive(unsigned offset, bool high) override {
    const auto r = requests_.find(offset);
    return r != requests_.end() &&
           gpiod_line_request_set_value(r->second, offset, high ? GPIOD_LINE_VALUE_ACTIVE : GPIOD_LINE_VALUE_INACTIVE) == 0;
  }
  std::optional<bool> read(unsigned offset) override {
    const auto r = requests_.find(offset);
    if (r == requests_.end()) return std::nullopt;
    const gpiod_line_value v = gpiod_line_request_get_value(r->second, offset);
    if (v == GPIOD_LINE_VALUE_ERROR) return std::nullopt;
    return v == GPIOD_LINE_VALUE_ACTIVE;
  }
  [[nodiscard]] std::string describe() const override { return name_; }

 private:
  // One request for line `offset` with settings `s`.
  bool claim(unsigned offset, gpiod_line_settings* s) {
    const std::unique_ptr<gpiod_line_config, LineConfigFree> lc(gpiod_line_config_new());
    const std::unique_ptr<gpiod_request_config, RequestConfigFree> rc(gpiod_request_config_new());
    if (!lc || !rc || gpiod_line_config_add_line_settings(lc.get(), &offset, 1, s) != 0) return false;
    gpiod_request_config_set_consumer(rc.get(), kConsumer);
    gpiod_line_request* r = gpiod_chip_request_lines(chip_, rc.get(), lc.get());
    if (!r) return false;
    requests_[offset] = r;
    return true;
  }

  gpiod_chip* chip_;
  std::string name_;
  std::map<unsigned, gpiod_line_request*> requests_;
};

}  // namespace

std::unique_ptr<LineDriver> open_gpiod_driver(const std::string& chip, const std::string& name) {
  gpiod_chip* c = open_chip(chip);
  return c ? std::make_unique<GpiodDriver>(c, name) : nullptr;
}

}  // namespace sw::hal
