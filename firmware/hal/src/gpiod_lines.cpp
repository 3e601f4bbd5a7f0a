#include "gpiod_lines.hpp"

#include <gpiod.h>

#include <map>
#include <sstream>

namespace sw::hal {
namespace {

constexpr const char* kConsumer = "stereoweighd";

class GpiodLines final : public Lines {
 public:
  GpiodLines(gpiod_chip* chip, gpiod_line* trigger, gpiod_line* led, gpiod_line* gate, gpiod_line* service, std::string desc)
      : chip_(chip), trigger_(trigger), led_(led), gate_(gate), service_(service), desc_(std::move(desc)) {}
  ~GpiodLines() override {
    gpiod_line_set_value(led_, 0);  // never leave the LEDs on
    for (gpiod_line* l : {trigger_, led_, gate_, service_})
      if (l) gpiod_line_release(l);
    gpiod_chip_close(chip_);
  }
  [[nodiscard]] std::optional<bool> get(Input input) override {
    gpiod_line* l = input == Input::kGateClosed ? gate_ : service_;
    if (!l) return std::nullopt;
    const int v = gpiod_line_get_value(l);
    if (v < 0) return std::nullopt;
    return v == 0;  // dry contact to ground with a pull-up: closed reads low
  }
  bool set(Line line, bool value) override {
    return gpiod_line_set_value(line == Line::kTrigger ? trigger_ : led_, value ? 1 : 0) == 0;
  }
  [[nodiscard]] std::string describe() const override { return desc_; }

 private:
  gpiod_chip* chip_;
  gpiod_line* trigger_;
  gpiod_line* led_;
  gpiod_line* gate_;
  gpiod_line* service_;
  std::string desc_;
};

}  // namespace

std::unique_ptr<Lines> make_gpiod_lines(const std::string& spec, std::string& error) {
  const auto colon = spec.find(':');
  if (colon == std::string::npos) {
    error = "gpiod spec must be CHIP:trigger=N,led=M, got '" + spec + "'";
    return nullptr;
  }
  const std::string chip_name = spec.substr(0, colon);
  std::map<std::string, unsigned> pins;
  std::stringstream ss(spec.substr(colon + 1));
  for (std::string kv; std::getline(ss, kv, ',');) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      error = "gpiod spec: '" + kv + "' is not NAME=OFFSET";
      return nullptr;
    }
    pins[kv.substr(0, eq)] = static_cast<unsigned>(std::stoul(kv.substr(eq + 1)));
  }
  if (!pins.count("trigger") || !pins.count("led")) {
    error = "gpiod spec needs trigger= and led=";
    return nullptr;
  }
  gpiod_chip* chip = gpiod_chip_open_lookup(chip_name.c_str());
  if (!chip) {
    error = "gpiod: cannot open " + chip_name;
    return nullptr;
  }
  gpiod_line* trig = gpiod_chip_get_line(chip, pins["trigger"]);
  gpiod_line* led = gpiod_chip_get_line(chip, pins["led"]);
  if (!trig || !led || gpiod_line_request_output(trig, kConsumer, 0) != 0 || gpiod_line_request_output(led, kConsumer, 0) != 0) {
    error = "gpiod: cannot request lines " + std::to_string(pins["trigger"]) + "," + std::to_string(pins["led"]) + " on " + chip_name;
    gpiod_chip_close(chip);
    return nullptr;
  }
  auto input = [&](const char* name) -> gpiod_line* {
    if (!pins.count(name)) return nullptr;
    gpiod_line* l = gpiod_chip_get_line(chip, pins[name]);
    return l && gpiod_line_request_input(l, kConsumer) == 0 ? l : nullptr;
  };
  gpiod_line* gate = input("gate");
  gpiod_line* service = input("service");
  return std::make_unique<GpiodLines>(chip, trig, led, gate, service, "gpiod:" + spec);
}

}  // namespace sw::hal
