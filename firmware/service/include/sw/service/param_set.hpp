#pragma once
// A parameter set: every field of the schema (declarations/param_schema.json)
// with a value that the schema accepts. Built from defaults, read from a
// container, changed one field at a time; never half-valid.
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "sw/service/schema.hpp"
#include "sw/service/sha256.hpp"

namespace sw::service {

class ParamSet {
 public:
  [[nodiscard]] static ParamSet defaults();
  // Throws ServiceError(invalid_set) with the reason: damaged container, a
  // schema newer than this firmware, an unknown key, a value out of range.
  // Older schemas are migrated: fields they lack take their defaults.
  [[nodiscard]] static ParamSet from_container(const std::string& bytes);
  [[nodiscard]] std::string to_container(const std::string& id) const;

  [[nodiscard]] const nlohmann::json& at(const std::string& key) const;
  [[nodiscard]] double f64(const std::string& key) const { return at(key).get<double>(); }
  [[nodiscard]] int i(const std::string& key) const { return at(key).get<int>(); }
  [[nodiscard]] bool b(const std::string& key) const { return at(key).get<bool>(); }
  [[nodiscard]] std::string s(const std::string& key) const { return at(key).get<std::string>(); }
  [[nodiscard]] std::vector<double> v(const std::string& key) const { return at(key).get<std::vector<double>>(); }

  // A copy with one field changed; throws like Schema::check.
  [[nodiscard]] ParamSet with(const std::string& key, const nlohmann::json& value) const;
  [[nodiscard]] std::vector<std::string> diff(const ParamSet& other) const;
  [[nodiscard]] bool metrological_diff(const ParamSet& other) const;
  [[nodiscard]] std::string payload() const;
  [[nodiscard]] const nlohmann::json& settings() const { return settings_; }

  // Set when read from or written to a container.
  std::string id;
  Digest sha256{};

 private:
  nlohmann::json settings_ = nlohmann::json::object();
};

}  // namespace sw::service
