#include "sw/service/param_set.hpp"

#include "sw/service/container.hpp"
#include "sw/service/error.hpp"

namespace sw::service {
namespace {
using json = nlohmann::json;

}  // namespace

ParamSet ParamSet::defaults() {
  ParamSet p;
  for (const auto& f : Schema::get().fields()) p.settings_[f.key] = f.def;
  return p;
}

ParamSet ParamSet::from_container(const std::string& bytes) {
  ContainerFile c = decode_container(bytes);
  const Schema& s = Schema::get();
  if (c.schema_version > s.version())
    throw ServiceError(Err::k_invalid_set, "parameter set '" + c.id + "' has schema version " +
                                               std::to_string(c.schema_version) + "; this firmware knows up to " +
                                               std::to_string(s.version()) + ": update the firmware first");
  if (c.schema_version < 1) throw ServiceError(Err::k_invalid_set, "schema version 0 is not a parameter set");
  json doc;
  try {
    doc = json::parse(c.payload);
  } catch (const json::exception& e) {
    throw ServiceError(Err::k_invalid_set, "parameter set payload is not JSON: " + std::string(e.what()));
  }
  if (!doc.is_object() || !doc.contains("settings") || !doc["settings"].is_object())
    throw ServiceError(Err::k_invalid_set, "parameter set payload has no settings object");
  ParamSet p = defaults();  // migration: fields an older schema lacks keep their defaults
  for (auto it = doc["settings"].begin(); it != doc["settings"].end(); ++it) {
    try {
      s.check(it.key(), it.value());
    } catch (const ServiceError& e) {
      throw ServiceError(Err::k_invalid_set, std::string("parameter set '") + c.id + "': " + e.what());
    }
    p.settings_[it.key()] = it.value();
  }
  p.id = c.id;
  p.sha256 = c.sha256;
  return p;
}

std::string ParamSet::payload() const { return json{{"settings", settings_}}.dump(); }

std::string ParamSet::to_container(const std::string& new_id) const {
  return encode_container(new_id, Schema::get().version(), payload());
}

const json& ParamSet::at(const std::string& key) const {
  const auto it = settings_.find(key);
  if (it == settings_.end()) throw ServiceError(Err::k_not_found, "unknown setting '" + key + "'");
  return *it;
}

ParamSet ParamSet::with(const std::string& key, const json& value) const {
  Schema::get().check(key, value);
  ParamSet p = *this;
  p.settings_[key] = value;
  p.id.clear();
  p.sha256 = {};
  return p;
}

std::vector<std::string> ParamSet::diff(const ParamSet& o) const {
  std::vector<std::string> out;
  for (const auto& f : Schema::get().fields())
    if (at(f.key) != o.at(f.key)) out.push_back(f.key);
  return out;
}

bool ParamSet::metrological_diff(const ParamSet& o) const {
  for (const auto& k : diff(o))
    if (Schema::get().find(k)->metrological) return true;
  return false;
}

}  // namespace sw::service
