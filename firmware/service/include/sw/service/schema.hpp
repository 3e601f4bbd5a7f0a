#pragma once
// A declared schema and its one validator, driven by the declaration's table
// of fields: the parameter-set schema (declarations/param_schema.json) and
// the app's run configuration (firmware/app/declarations/run_config.json).
#include <nlohmann/json.hpp>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace sw::service {

struct FieldDecl {
  std::string key, type, unit, desc;
  nlohmann::json def;
  bool has_range = false;
  double min = 0, max = 0;
  std::vector<std::string> values;  // enum
  bool metrological = false;
  bool required = false;  // no default: a document must give it
  std::string param;      // the parameter-set key this field seeds ("" none)
  std::string adjust;     // the name of the rule that may adjust its value ("" none)
};

// What validate() found, in libcamera's CameraConfiguration::validate()
// shape: valid as given, adjusted to what can be used, or refused.
enum class Validity { kValid, kAdjusted, kInvalid };

struct Validated {
  Validity status = Validity::kValid;
  nlohmann::json values = nlohmann::json::object();  // every field by dotted key: given, adjusted or default
  std::vector<std::string> notes;                    // each adjustment, or each reason for refusing
};

// An adjustment rule: the value that can be used instead of `v` (v itself
// when it can be used as it is).
using Adjuster = std::function<nlohmann::json(const nlohmann::json& v)>;

class Schema {
 public:
  // The parameter-set schema.
  static const Schema& get();
  // A schema from a declaration ({"fields": [...]}); a field that names a
  // "param" takes type, default, range, unit and description from the
  // parameter-set schema, so a value has one range wherever it is given.
  explicit Schema(const nlohmann::json& declaration);

  [[nodiscard]] int version() const { return version_; }
  [[nodiscard]] const std::vector<FieldDecl>& fields() const { return fields_; }
  [[nodiscard]] const FieldDecl* find(const std::string& key) const;
  // Throws ServiceError(not_found | bad_request | out_of_range) naming the key.
  void check(const std::string& key, const nlohmann::json& v) const;
  // A nested document ({"a": {"b": 1}} is key a.b): every field checked,
  // unknown and missing required keys refused, the rest defaulted; fields
  // with an "adjust" rule go through `adjusters` (a rule without an adjuster
  // is a programming error: std::logic_error).
  [[nodiscard]] Validated validate(const nlohmann::json& doc, const std::map<std::string, Adjuster>& adjusters = {}) const;

 private:
  void walk(const nlohmann::json& obj, const std::string& prefix, Validated& out) const;
  [[nodiscard]] bool is_section(const std::string& prefix) const;
  int version_ = 0;
  std::vector<FieldDecl> fields_;
};

}  // namespace sw::service
