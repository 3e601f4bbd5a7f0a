// Refused attempts in the event log: logged at once the first time, then at
// most once a kRefusalWindow per type and source with the count between, so
// a flood of refused writes grows the log by an entry a minute and never
// moves the audit counter (a refusal changes nothing).
#include "service_port/settings_keeper.hpp"

namespace sw::app {

void SettingsKeeper::refused(const std::string& type, const std::string& source, const std::string& details) {
  std::lock_guard lk(mu_);
  refused_locked(type, source, details);
}

void SettingsKeeper::refused_locked(const std::string& type, const std::string& source, const std::string& details) {
  const auto now = std::chrono::steady_clock::now();
  auto [it, first] = refusals_.try_emplace({type, source});
  Tally& t = it->second;
  if (!first && now - t.logged < kRefusalWindow) {
    ++t.unlogged;
    t.last = details;
    return;
  }
  const std::string more = t.unlogged ? "; " + std::to_string(t.unlogged) + " more refused since the last entry" : "";
  t = Tally{now, 0, {}};
  append({type, source, "", store_.status().set.id, details + more, false});
}

SettingsKeeper::~SettingsKeeper() {
  std::lock_guard lk(mu_);
  for (const auto& [key, t] : refusals_)
    if (t.unlogged) try {
        append({key.first, key.second, "", store_.status().set.id,
                     std::to_string(t.unlogged) + " refused since the last entry, the last: " + t.last, false});
      } catch (const std::exception&) {
        // the log cannot be written: nothing more can be done at shutdown
      }
}

}  // namespace sw::app
