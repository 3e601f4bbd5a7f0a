#include "sw/service/param_set.hpp"

#include "param_schema_decl.hpp"
#include "sw/service/container.hpp"
#include "sw/service/error.hpp"

namespace sw::service {
namespace {
using json = nlohmann::json;

// "f64[9]" -> 9; 0 for a scalar type.
std::size_t array_len(const std::string& type) {
  const auto b = type.find('[');
  return b == std::string::npos ? 0 : std::stoul(type.substr(b + 1));
}
bool is_number(const json& v) { return v.is_number() && !v.is_boolean(); }

}  // namespace

Schema::Schema() {
  const json d = json::parse(decl::kSchemaJson);
  version_ = d.at("schema_version").get<int>();
  for (const auto& f : d.at("fields")) {
    FieldDecl fd;
    fd.key = f.at("key");
    fd.type = f.at("type");
    fd.def = f.at("default");
    fd.metrological = f.at("metrological");
    fd.unit = f.value("unit", "");
    fd.desc = f.value("desc", "");
    if (f.contains("min")) {
      fd.has_range = true;
      fd.min = f.at("min");
      fd.max = f.at("max");
    }
    if (f.contains("values")) fd.values = f.at("values").get<std::vector<std::string>>();
    fields_.push_back(std::move(fd));
  }
}

const Schema& Schema::get() {
  static const Schema s;
  return s;
}

const FieldDecl* Schema::find(const std::string& key) const {
  for (const auto& f : fields_)
    if (f.key == key) return &f;
  return nullptr;
}

void Schema::check(const std::string& key, const json& v) const {
  const FieldDecl* f = find(key);
  if (!f) throw ServiceError(Err::k_not_found, "unknown setting '" + key + "'");
  auto bad = [&](const std::string& want) { throw ServiceError(Err::k_bad_request, key + ": expected " + want + ", got " + v.dump()); };
  const std::size_t n = array_len(f->type);
  if (n) {
    if (!v.is_array() || v.size() != n) bad(std::to_string(n) + " numbers");
    for (const auto& x : v) {
      if (!is_number(x) || !std::isfinite(x.get<double>())) bad("finite numbers");
      if (f->has_range && (x.get<double>() < f->min || x.get<double>() > f->max))
        throw ServiceError(Err::k_out_of_range, key + ": " + v.dump() + " has a value outside " + json(f->min).dump() +
                                                    " .. " + json(f->max).dump());
    }
    return;
  }
  if (f->type == "sha256") {
    const bool ok = v.is_string() && (v.get<std::string>().empty() ||
                                      (v.get<std::string>().size() == 64 &&
                                       v.get<std::string>().find_first_not_of("0123456789abcdef") == std::string::npos));
    if (!ok) bad("64 lower-case hex digits or \"\"");
  } else if (f->type == "bool") {
    if (!v.is_boolean()) bad("true or false");
  } else if (f->type == "enum") {
    if (!v.is_string()) bad("one of the listed values");
    for (const auto& e : f->values)
      if (e == v.get<std::string>()) return;
    throw ServiceError(Err::k_out_of_range, key + ": '" + v.get<std::string>() + "' is not one of its values");
  } else if (f->type == "int" || f->type == "f64") {
    if (!is_number(v)) bad("a number");
    if (f->type == "int" && !v.is_number_integer()) bad("an integer");
    const double x = v.get<double>();
    if (!std::isfinite(x)) bad("a finite number");
    if (f->has_range && (x < f->min || x > f->max))
      throw ServiceError(Err::k_out_of_range, key + ": " + v.dump() + " outside " + json(f->min).dump() + " .. " +
                                                  json(f->max).dump());
  } else {
    bad("a value of type " + f->type);
  }
}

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
