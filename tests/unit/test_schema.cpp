// The declared-schema validator on a declaration written here: nested keys,
// defaults, refusals, adjustments, and fields that borrow a parameter's range.
#include <gtest/gtest.h>

#include <stdexcept>

#include "sw/service/schema.hpp"

namespace sw::service {
namespace {
using json = nlohmann::json;

const Schema& example() {
  static const Schema s(json::parse(R"({"fields": [
    {"key": "name", "type": "path", "required": true, "desc": "x"},
    {"key": "net.port", "type": "int", "default": 80, "min": 1, "max": 65535, "desc": "x"},
    {"key": "net.rate", "type": "int", "default": 10, "min": 1, "max": 1000, "adjust": "even", "desc": "x"},
    {"key": "retries", "param": "capture.retries"}
  ]})"));
  return s;
}

const std::map<std::string, Adjuster> kEven = {{"even", [](const json& v) { return json(v.get<int>() / 2 * 2); }}};

TEST(Schema, NestedKeysAreCheckedAndTheRestDefaulted) {
  const Validated v = example().validate(json::parse(R"({"name": "a", "net": {"port": 8080}})"), kEven);
  EXPECT_EQ(v.status, Validity::kValid);
  EXPECT_TRUE(v.notes.empty());
  EXPECT_EQ(v.values["net.port"], 8080);
  EXPECT_EQ(v.values["net.rate"], 10);
  EXPECT_EQ(v.values["retries"], Schema::get().find("capture.retries")->def);
}

TEST(Schema, EveryFaultIsNamedAndNothingIsAdjustedInARefusedDocument) {
  const Validated v = example().validate(
      json::parse(R"({"net": {"port": 0, "rate": 7, "mtu": 1500}, "retries": 99, "extra": {}})"), kEven);
  EXPECT_EQ(v.status, Validity::kInvalid);
  std::string all;
  for (const auto& n : v.notes) all += n + "\n";
  for (const char* named : {"net.port", "unknown key 'net.mtu'", "retries", "unknown key 'extra'", "missing key 'name'"})
    EXPECT_NE(all.find(named), std::string::npos) << named << " in\n" << all;
  EXPECT_EQ(v.notes.size(), 5u) << all;
}

TEST(Schema, AFieldThatNamesAParameterTakesItsRange) {
  const FieldDecl* p = Schema::get().find("capture.retries");
  const Validated over = example().validate(json{{"name", "a"}, {"retries", static_cast<int>(p->max) + 1}}, kEven);
  EXPECT_EQ(over.status, Validity::kInvalid);
  const Validated at = example().validate(json{{"name", "a"}, {"retries", static_cast<int>(p->max)}}, kEven);
  EXPECT_EQ(at.status, Validity::kValid);
}

TEST(Schema, AnAdjustedValueIsReplacedAndSaid) {
  const Validated v = example().validate(json::parse(R"({"name": "a", "net": {"rate": 7}})"), kEven);
  EXPECT_EQ(v.status, Validity::kAdjusted);
  EXPECT_EQ(v.values["net.rate"], 6);
  ASSERT_EQ(v.notes.size(), 1u);
  EXPECT_EQ(v.notes[0], "net.rate: 7 adjusted to 6");
}

TEST(Schema, ADeclarationThatCannotWorkIsRefusedWhenBuilt) {
  EXPECT_THROW(Schema(json::parse(R"({"fields": [{"key": "a", "type": "float", "default": 1}]})")), std::logic_error);
  EXPECT_THROW(Schema(json::parse(R"({"fields": [{"key": "a", "param": "no.such"}]})")), std::logic_error);
  EXPECT_THROW((void)example().validate(json{{"name", "a"}}), std::logic_error);  // no adjuster for "even"
}

TEST(Schema, ADocumentThatIsNotAnObjectIsRefused) {
  for (const json& d : {json::array(), json(3), json("x"), json(nullptr)})
    EXPECT_EQ(example().validate(d, kEven).status, Validity::kInvalid) << d.dump();
}

}  // namespace
}  // namespace sw::service
