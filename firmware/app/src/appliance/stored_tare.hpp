#pragma once
// The measure command's stored tare: the disparity map of a scene's tare
// pair, kept beside the pair (tare/stored_disparity.pfm) and reused while
// what made it is unchanged, as the box keeps its tare between cycles. The
// key is SHA-256 over this executable's identity (path, size, time),
// calib.yml and the two tare images:
// the matcher is deterministic (the same bits on any thread count), so the
// same key means the same map.
#include <filesystem>
#include <optional>
#include <string>

#include "sw/core/image/plane.hpp"

namespace sw::app {

[[nodiscard]] std::string stored_tare_key(const std::filesystem::path& scene);

// The stored map when its key matches and it has the rectified frame's size;
// nothing when it is missing, stale, damaged or of another size (then the
// tare is matched again).
[[nodiscard]] std::optional<core::Disparity> load_stored_tare(const std::filesystem::path& scene, const std::string& key,
                                                              int width, int height);

// Best effort (a read-only scene folder just is not cached): the key file is
// removed first and written last, each through a rename, so a key on disk
// always names a complete map.
bool store_tare(const std::filesystem::path& scene, const std::string& key, const core::Disparity& d);

}  // namespace sw::app
