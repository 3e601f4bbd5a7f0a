#include "sw/service/codec.hpp"

#include <cstring>
#include <nlohmann/json.hpp>

#include "sw/service/error.hpp"

namespace sw::service {
namespace {

struct Table {
  std::vector<MessageSpec> messages;
  Table() {
    const auto d = nlohmann::json::parse(decl::kProtocolJson);
    for (const auto& m : d.at("messages")) {
      MessageSpec s;
      s.type = m.at("type");
      s.name = m.at("name");
      for (const auto& f : m.at("request")) s.request.push_back({f.at("name"), f.at("t")});
      for (const auto& f : m.at("response")) s.response.push_back({f.at("name"), f.at("t")});
      messages.push_back(std::move(s));
    }
  }
};
const Table& table() {
  static const Table t;
  return t;
}

int int_width(const std::string& t) {
  if (t == "u8") return 1;
  if (t == "u16") return 2;
  if (t == "u32") return 4;
  if (t == "u64") return 8;
  return 0;
}

[[noreturn]] void bad(const std::string& why) { throw ServiceError(Err::k_bad_request, why); }

}  // namespace

const MessageSpec* find_message(int type) {
  for (const auto& m : table().messages)
    if (m.type == type) return &m;
  return nullptr;
}
const MessageSpec* find_message(const std::string& name) {
  for (const auto& m : table().messages)
    if (m.name == name) return &m;
  return nullptr;
}

std::string encode_fields(const std::vector<FieldSpec>& spec, const Fields& f) {
  std::string out;
  for (const auto& fs : spec) {
    const auto it = f.find(fs.name);
    if (it == f.end()) bad("field '" + fs.name + "' missing");
    const Value& v = it->second;
    if (const int w = int_width(fs.t)) {
      const auto* x = std::get_if<std::uint64_t>(&v);
      if (!x) bad("field '" + fs.name + "' must be an integer");
      if (w < 8 && *x >> (8 * w)) bad("field '" + fs.name + "' does not fit " + fs.t);
      for (int i = 0; i < w; ++i) out.push_back(static_cast<char>((*x >> (8 * i)) & 0xff));
    } else if (fs.t == "f64") {
      const auto* x = std::get_if<double>(&v);
      if (!x) bad("field '" + fs.name + "' must be a number");
      std::uint64_t bits = 0;
      std::memcpy(&bits, x, 8);
      for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
    } else {
      const auto* x = std::get_if<std::string>(&v);
      if (!x) bad("field '" + fs.name + "' must be bytes");
      if (fs.t == "hash") {
        if (x->size() != 32) bad("field '" + fs.name + "' must be 32 bytes");
      } else {
        if (x->size() > 0xffff) bad("field '" + fs.name + "' longer than 65535 bytes");
        out.push_back(static_cast<char>(x->size() & 0xff));
        out.push_back(static_cast<char>(x->size() >> 8));
      }
      out += *x;
    }
  }
  return out;
}

Fields decode_fields(const std::vector<FieldSpec>& spec, const std::string& p) {
  Fields f;
  std::size_t at = 0;
  auto need = [&](std::size_t n, const std::string& name) {
    if (p.size() - at < n) bad("payload ends inside field '" + name + "'");
  };
  auto le = [&](int w) {
    std::uint64_t x = 0;
    for (int i = w - 1; i >= 0; --i) x = (x << 8) | static_cast<std::uint8_t>(p[at + static_cast<std::size_t>(i)]);
    at += static_cast<std::size_t>(w);
    return x;
  };
  for (const auto& fs : spec) {
    if (const int w = int_width(fs.t)) {
      need(static_cast<std::size_t>(w), fs.name);
      f[fs.name] = le(w);
    } else if (fs.t == "f64") {
      need(8, fs.name);
      const std::uint64_t bits = le(8);
      double x = 0;
      std::memcpy(&x, &bits, 8);
      f[fs.name] = x;
    } else {
      std::size_t n = 32;
      if (fs.t != "hash") {
        need(2, fs.name);
        n = static_cast<std::size_t>(le(2));
      }
      need(n, fs.name);
      f[fs.name] = p.substr(at, n);
      at += n;
    }
  }
  if (at != p.size()) bad(std::to_string(p.size() - at) + " bytes after the last field");
  return f;
}

std::uint64_t u(const Fields& f, const std::string& name) {
  const auto it = f.find(name);
  if (it == f.end() || !std::holds_alternative<std::uint64_t>(it->second)) bad("field '" + name + "' missing");
  return std::get<std::uint64_t>(it->second);
}
const std::string& s(const Fields& f, const std::string& name) {
  const auto it = f.find(name);
  if (it == f.end() || !std::holds_alternative<std::string>(it->second)) bad("field '" + name + "' missing");
  return std::get<std::string>(it->second);
}
double d(const Fields& f, const std::string& name) {
  const auto it = f.find(name);
  if (it == f.end() || !std::holds_alternative<double>(it->second)) bad("field '" + name + "' missing");
  return std::get<double>(it->second);
}

}  // namespace sw::service
