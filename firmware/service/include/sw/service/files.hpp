#pragma once
// The two ways the box touches files in its data directory: a whole-file
// read, and a durable replacement that a power cut leaves either old or new.
#include <optional>
#include <string>
#include <string_view>

namespace sw::service {

// The file's bytes; nothing when it cannot be opened.
[[nodiscard]] std::optional<std::string> read_file(const std::string& path);

// Writes `bytes` to path.new (created with `mode`, before the umask), fsyncs
// it, renames it over `path` and fsyncs the directory. Throws
// ServiceError(k_store_failed) naming the step that failed; `path` is then
// untouched. A secret (the device key) is written 0600 from its first byte:
// never readable by others, not even between the write and a chmod.
// (ParamStore keeps its own sequence, because its power-cut test interrupts
// it between these steps.)
void durable_write(const std::string& path, std::string_view bytes, unsigned mode = 0644);

}  // namespace sw::service
