#include "sw/service/schema.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "param_schema_decl.hpp"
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
bool is_sha256_hex(const std::string& s) {
  return s.size() == 64 && s.find_first_not_of("0123456789abcdef") == std::string::npos;
}

// The reason a value does not fit its field, "" when it fits.
std::string out_of_range(const FieldDecl& f, double x) {
  if (!f.has_range || (x >= f.min && x <= f.max)) return {};
  return "outside " + json(f.min).dump() + " .. " + json(f.max).dump();
}

struct Verdict {
  Err code = Err::k_bad_request;
  std::string why;  // "" fits
};
using TypeCheck = Verdict (*)(const FieldDecl&, const json&);

Verdict expected(const std::string& what, const json& v, bool ok) {
  return {Err::k_bad_request, ok ? "" : "expected " + what + ", got " + v.dump()};
}

Verdict check_number(const FieldDecl& f, const json& v) {
  if (!is_number(v) || !std::isfinite(v.get<double>())) return expected("a finite number", v, false);
  if (f.type == "int" && !v.is_number_integer()) return expected("an integer", v, false);
  const std::string why = out_of_range(f, v.get<double>());
  return {Err::k_out_of_range, why.empty() ? "" : v.dump() + " " + why};
}
Verdict check_bool(const FieldDecl&, const json& v) { return expected("true or false", v, v.is_boolean()); }
Verdict check_str(const FieldDecl&, const json& v) { return expected("text", v, v.is_string()); }
Verdict check_path(const FieldDecl&, const json& v) {
  return expected("a path", v, v.is_string() && !v.get<std::string>().empty());
}
Verdict check_sha256(const FieldDecl&, const json& v) {
  const bool ok = v.is_string() && (v.get<std::string>().empty() || is_sha256_hex(v.get<std::string>()));
  return expected("64 lower-case hex digits or \"\"", v, ok);
}
Verdict check_enum(const FieldDecl& f, const json& v) {
  if (!v.is_string()) return expected("one of the listed values", v, false);
  for (const auto& e : f.values)
    if (e == v.get<std::string>()) return {};
  return {Err::k_out_of_range, "'" + v.get<std::string>() + "' is not one of its values"};
}
Verdict check_array(const FieldDecl& f, const json& v) {
  const std::size_t n = array_len(f.type);
  if (!v.is_array() || v.size() != n) return expected(std::to_string(n) + " numbers", v, false);
  for (const auto& x : v) {
    if (!is_number(x) || !std::isfinite(x.get<double>())) return expected("finite numbers", v, false);
    const std::string why = out_of_range(f, x.get<double>());
    if (!why.empty()) return {Err::k_out_of_range, v.dump() + " has a value " + why};
  }
  return {};
}

const std::map<std::string, TypeCheck> kTypes = {
    {"int", check_number}, {"f64", check_number}, {"bool", check_bool},     {"str", check_str},
    {"path", check_path},  {"enum", check_enum},  {"sha256", check_sha256},
};

TypeCheck type_check(const std::string& type) {
  if (array_len(type)) return check_array;
  const auto it = kTypes.find(type);
  if (it == kTypes.end()) throw std::logic_error("schema: unknown type '" + type + "'");
  return it->second;
}

FieldDecl field_of(const json& f, const Schema* params) {
  FieldDecl fd;
  fd.key = f.at("key");
  fd.param = f.value("param", "");
  if (!fd.param.empty()) {
    const FieldDecl* p = params ? params->find(fd.param) : nullptr;
    if (!p) throw std::logic_error("schema: " + fd.key + " names no parameter '" + fd.param + "'");
    fd = *p;
    fd.key = f.at("key");
    fd.param = f.at("param");
  }
  fd.type = f.value("type", fd.type);
  fd.required = f.value("required", false);
  if (!fd.required && fd.param.empty()) fd.def = f.at("default");
  fd.metrological = f.value("metrological", fd.metrological);
  fd.unit = f.value("unit", fd.unit);
  fd.desc = f.value("desc", fd.desc);
  fd.adjust = f.value("adjust", "");
  if (f.contains("min")) {
    fd.has_range = true;
    fd.min = f.at("min");
    fd.max = f.at("max");
  }
  if (f.contains("values")) fd.values = f.at("values").get<std::vector<std::string>>();
  (void)type_check(fd.type);  // an unknown type is refused when the schema is built, not when a value arrives
  return fd;
}

}  // namespace

Schema::Schema(const json& d) {
  version_ = d.value("schema_version", 0);
  const bool has_params = std::any_of(d.at("fields").begin(), d.at("fields").end(),
                                      [](const json& f) { return f.contains("param"); });
  for (const auto& f : d.at("fields")) fields_.push_back(field_of(f, has_params ? &get() : nullptr));
}

const Schema& Schema::get() {
  static const Schema s(json::parse(decl::kSchemaJson));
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
  const Verdict r = type_check(f->type)(*f, v);
  if (!r.why.empty()) throw ServiceError(r.code, key + ": " + r.why);
}

bool Schema::is_section(const std::string& prefix) const {
  for (const auto& f : fields_)
    if (f.key.rfind(prefix + ".", 0) == 0) return true;
  return false;
}

void Schema::walk(const json& obj, const std::string& prefix, Validated& out) const {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    const std::string key = prefix + it.key();
    if (find(key)) {
      try {
        check(key, it.value());
        out.values[key] = it.value();
      } catch (const ServiceError& e) {
        out.notes.emplace_back(e.what());
      }
    } else if (it.value().is_object() && is_section(key)) {
      walk(it.value(), key + ".", out);
    } else {
      out.notes.push_back("unknown key '" + key + "'");
    }
  }
}

Validated Schema::validate(const json& doc, const std::map<std::string, Adjuster>& adjusters) const {
  Validated out;
  if (!doc.is_object()) {
    out.status = Validity::kInvalid;
    out.notes.emplace_back("expected a JSON object");
    return out;
  }
  walk(doc, "", out);
  for (const auto& f : fields_)
    if (!out.values.contains(f.key) && f.required) out.notes.push_back("missing key '" + f.key + "'");
  if (!out.notes.empty()) {
    out.status = Validity::kInvalid;
    return out;
  }
  for (const auto& f : fields_) {
    if (!out.values.contains(f.key)) out.values[f.key] = f.def;
    if (f.adjust.empty()) continue;
    const auto a = adjusters.find(f.adjust);
    if (a == adjusters.end()) throw std::logic_error("schema: no adjuster for rule '" + f.adjust + "'");
    const json used = a->second(out.values[f.key]);
    if (used == out.values[f.key]) continue;
    out.notes.push_back(f.key + ": " + out.values[f.key].dump() + " adjusted to " + used.dump());
    out.values[f.key] = used;
    out.status = Validity::kAdjusted;
  }
  return out;
}

}  // namespace sw::service
