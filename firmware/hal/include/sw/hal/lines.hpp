#pragma once
// Trigger and LED output lines, optional inputs. Backends: "sim" (records
// every edge with its time; can be told to fail) and, in a build with
// libgpiod (v1), "gpiod:CHIP:trigger=N,led=M" (gpiod_lines.cpp; elsewhere
// make_lines says the build has none).
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sw/hal/clock.hpp"

namespace sw::hal {

enum class Line { kTrigger, kLed };
enum class Input { kGateClosed, kService };

struct Edge {
  Line line;
  bool value;
  std::int64_t t_ns;
};

class Lines {
 public:
  virtual ~Lines() = default;
  // false when the line could not be driven
  virtual bool set(Line line, bool value) = 0;
  // nullopt when the input is not wired (not configured)
  [[nodiscard]] virtual std::optional<bool> get(Input input) = 0;
  [[nodiscard]] virtual std::string describe() const = 0;
};

// "sim" or "sim:inputs=FILE": inputs are read from FILE (JSON,
// {"gate_closed": true, "service": false}) at every get(), so a test can
// drive the inputs of a running daemon.
class SimLines final : public Lines {
 public:
  explicit SimLines(Clock& clock, std::string inputs_file = {}) : clock_(clock), inputs_(std::move(inputs_file)) {}
  [[nodiscard]] std::optional<bool> get(Input input) override;
  bool set(Line line, bool value) override {
    if (fail_) return false;
    edges_.push_back({line, value, clock_.now_ns()});
    if (edges_.size() > kMaxEdges) edges_.erase(edges_.begin(), edges_.begin() + static_cast<std::ptrdiff_t>(kMaxEdges / 2));
    return true;
  }
  [[nodiscard]] std::string describe() const override { return "sim"; }
  void set_fail(bool f) { fail_ = f; }
  [[nodiscard]] const std::vector<Edge>& edges() const { return edges_; }

 private:
  static constexpr std::size_t kMaxEdges = 4096;  // a bounded log: the daemon runs for months
  Clock& clock_;
  std::string inputs_;
  std::vector<Edge> edges_;
  bool fail_ = false;
};

[[nodiscard]] std::unique_ptr<Lines> make_lines(const std::string& spec, Clock& clock, std::string& error);

}  // namespace sw::hal
