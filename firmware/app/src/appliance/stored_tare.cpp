#include "appliance/stored_tare.hpp"

#include <fstream>
#include <system_error>

#include "sw/core/error.hpp"
#include "sw/core/image/pfm.hpp"
#include "sw/service/sha256.hpp"

namespace sw::app {
namespace {

namespace fs = std::filesystem;

fs::path map_path(const fs::path& scene) { return scene / "tare" / "stored_disparity.pfm"; }
fs::path key_path(const fs::path& scene) { return scene / "tare" / "stored_disparity.key"; }

void hash_file(service::Sha256& h, const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw core::Error(core::ErrorCode::kIo, "cannot read " + p.string());
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    h.update(buf, static_cast<std::size_t>(in.gcount()));
  }
  const std::string name = p.filename().string();
  h.update(name.data(), name.size());
}

}  // namespace

std::string stored_tare_key(const fs::path& scene) {
  service::Sha256 h;
  // this executable by path, size and time (every build changes them)
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  const std::string id = exe.string() + "|" + std::to_string(fs::file_size(exe)) + "|" +
                         std::to_string(fs::last_write_time(exe).time_since_epoch().count());
  h.update(id.data(), id.size());
  for (const char* f : {"calib.yml", "tare/left.png", "tare/right.png"}) hash_file(h, scene / f);
  return service::hex(h.final());
}

std::optional<core::Disparity> load_stored_tare(const fs::path& scene, const std::string& key, int width, int height) {
  std::ifstream k(key_path(scene));
  std::string stored;
  if (!std::getline(k, stored) || stored != key) return std::nullopt;
  try {
    core::Disparity d = core::read_pfm(map_path(scene).string());
    if (d.width() != width || d.height() != height) return std::nullopt;
    return d;
  } catch (const core::Error&) {
    return std::nullopt;
  }
}

bool store_tare(const fs::path& scene, const std::string& key, const core::Disparity& d) {
  std::error_code ec;
  fs::remove(key_path(scene), ec);
  try {
    const fs::path tmp = map_path(scene).string() + ".tmp";
    core::write_pfm(tmp.string(), d);
    fs::rename(tmp, map_path(scene));
    const fs::path ktmp = key_path(scene).string() + ".tmp";
    {
      std::ofstream out(ktmp, std::ios::trunc);
      out << key;
      if (!out.flush()) return false;
    }
    fs::rename(ktmp, key_path(scene));
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

}  // namespace sw::app
