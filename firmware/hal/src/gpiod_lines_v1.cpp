#include "gpiod_lines.hpp"

#include <gpiod.h>

#include <map>
#include <stdexcept>

namespace sw::hal {
namespace {

constexpr const char* kConsumer = "stereoweighd";

// libgpiod v1: one request per line; levels as driven (no ACTIVE_LOW flag:
// the polarity is WiredLines', so a test's fake sees what the chip sees).
class GpiodDriver final : public LineDriver {
 public:
  GpiodDriver(gpiod_chip* chip, std::string name) : chip_(chip), name_(std::move(name)) {}
  ~GpiodDriver() override {
    for (auto& [offset, line] : lines_) gpiod_line_release(line);
    gpiod_chip_close(chip_);
  }
  GpiodDriver(const GpiodDriver&) = delete;
  GpiodDriver& operator=(const GpiodDriver&) = delete;

  bool request_output(unsigned offset, bool high) override {
    gpiod_line* l = gpiod_chip_get_line(chip_, offset);
    if (!l || gpiod_line_request_output(l, kConsumer, high ? 1 : 0) != 0) return false;
    lines_[offset] = l;
    return true;
  }
  bool request_input(unsigned offset, Bias bias) override {
    static const std::map<Bias, int> kFlags = {{Bias::kAsIs, 0},
                                               {Bias::kPullUp, GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_UP},
                                               {Bias::kPullDown, GPIOD_LINE_REQUEST_FLAG_BIAS_PULL_DOWN}};
    gpiod_line* l = gpiod_chip_get_line(chip_, offset);
    if (!l || gpiod_line_request_input_flags(l, kConsumer, kFlags.at(bias)) != 0) return false;
    lines_[offset] = l;
    return true;
  }
  bool drive(unsigned offset, bool high) override {
    const auto l = lines_.find(offset);
    return l != lines_.end() && gpiod_line_set_value(l->second, high ? 1 : 0) == 0;
  }
  std::optional<bool> read(unsigned offset) override {
    const auto l = lines_.find(offset);
    if (l == lines_.end()) return std::nullopt;
    const int v = gpiod_line_get_value(l->second);
    if (v < 0) return std::nullopt;
    return v == 1;
  }
  [[nodiscard]] std::string describe() const override { return name_; }

 private:
  gpiod_chip* chip_;
  std::string name_;
  std::map<unsigned, gpiod_line*> lines_;
};

}  // namespace

std::unique_ptr<LineDriver> open_gpiod_driver(const std::string& chip, const std::string& name) {
  gpiod_chip* c = gpiod_chip_open_lookup(chip.c_str());  // a kernel name, label, path or number
  return c ? std::make_unique<GpiodDriver>(c, name) : nullptr;
}

}  // namespace sw::hal
