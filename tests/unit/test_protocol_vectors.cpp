// The bytes on the wire of every message (tests/data/protocol_vectors.json,
// written by the Python implementation) are what the firmware encodes from
// the same fields, and decode back to them.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "sw/service/codec.hpp"
#include "sw/service/frame.hpp"
#include "sw/service/sha256.hpp"

using namespace sw::service;
using json = nlohmann::json;

namespace {
std::string unhex(const std::string& h) {
  std::string out;
  for (std::size_t i = 0; i + 1 < h.size(); i += 2) out.push_back(static_cast<char>(std::stoi(h.substr(i, 2), nullptr, 16)));
  return out;
}
json vectors() {
  std::ifstream in(std::string(SW_TEST_DATA) + "/protocol_vectors.json");
  return json::parse(in);
}
Value to_value(const FieldSpec& f, const json& v) {
  if (f.t == "f64") return v.get<double>();
  if (f.t == "str") return v.get<std::string>();
  if (f.t == "bytes" || f.t == "hash") return unhex(v.at("hex").get<std::string>());
  return v.get<std::uint64_t>();
}
}  // namespace

TEST(ProtocolVectors, FirmwareEncodesAndDecodesEveryVectorByteForByte) {
  const json d = vectors();
  ASSERT_GE(d["vectors"].size(), 30u);
  int checked = 0;
  for (const auto& v : d["vectors"]) {
    const MessageSpec* m = find_message(v["type"].get<int>());
    ASSERT_TRUE(m) << v["message"];
    ASSERT_EQ(m->name, v["message"].get<std::string>());
    const auto& spec = v["kind"] == "request" ? m->request : m->response;
    Fields f;
    for (const auto& fs : spec) f[fs.name] = to_value(fs, v["fields"].at(fs.name));
    const std::string payload = encode_fields(spec, f);
    EXPECT_EQ(hex(payload.data(), payload.size()), v["payload_hex"].get<std::string>()) << v["message"] << " " << v["kind"];
    const Frame fr{1, static_cast<std::uint8_t>(m->type), static_cast<std::uint8_t>(v["flags"].get<int>()),
                   static_cast<std::uint16_t>(v["request_id"].get<int>()), payload};
    const std::string wire = encode_frame(fr);
    EXPECT_EQ(hex(wire.data(), wire.size()), v["frame_hex"].get<std::string>()) << v["message"] << " " << v["kind"];
    // and back
    FrameReader r(16384);
    const auto frames = r.feed(unhex(v["frame_hex"].get<std::string>()));
    ASSERT_EQ(frames.size(), 1u) << v["message"];
    EXPECT_EQ(frames[0].request_id, v["request_id"].get<int>());
    EXPECT_EQ(decode_fields(spec, frames[0].payload), f) << v["message"];
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(d["vectors"].size()));
}
