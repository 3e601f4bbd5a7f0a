#pragma once
// The exit codes of stereoweighd, every command's: one table, printed by
// `stereoweighd exit-codes` as the README's table (a test compares them).
#include <ostream>

#include "sw/core/error.hpp"

namespace sw::app {

inline constexpr int kExitDone = 0;
inline constexpr int kExitUsage = 2;       // a command line that does not parse
inline constexpr int kExitDamagedSet = 6;   // params verify: the file is no intact parameter set
inline constexpr int kExitConfig = 20;      // run: the configuration is invalid
inline constexpr int kExitHardware = 21;    // run: a backend could not be opened
inline constexpr int kExitModbus = 22;      // run: the Modbus port could not be opened
inline constexpr int kExitStore = 23;       // run: the data directory (parameter store, event log) cannot be used
inline constexpr int kExitService = 24;     // run: the service port could not be opened
inline constexpr int kExitSealedConfig = 25;  // run: sealed, and the configuration's metrological items changed
inline constexpr int kExitRs485 = 26;       // run: modbus.rtu.rs485 is set and the serial driver refuses RS-485 mode
inline constexpr int kExitCamera = 27;      // run: the cameras gave no frame kCameraFaultsToExit captures in a row
// Captures without a frame in a row after which `run` ends with kExitCamera:
// the camera backend restarts the cameras after each (the libcamera backend
// does), so five in a row (25 s at the default 5 s period) is a camera stack
// that its restarts do not mend; systemd starts the process, and libcamera
// with it, afresh.
inline constexpr int kCameraFaultsToExit = 5;
inline constexpr int kExitReboot = 75;      // run: asked to restart over the service port (systemd restarts it)

// The offline commands (disparity, measure) exit with core's error code.
constexpr int exit_code_of(core::ErrorCode e) { return static_cast<int>(e); }

struct ExitCodeDoc {
  int code;
  const char* meaning;
};

inline constexpr ExitCodeDoc kExitCodes[] = {
    {kExitDone, "done"},
    {kExitUsage, "usage: an unknown command or option, or an option's value refused (the message says which)"},
    {kExitDamagedSet, "`params verify`: the file is not an intact parameter set of a schema this firmware knows"},
    {exit_code_of(core::ErrorCode::kIo), "`disparity`, `measure`: a file missing, unreadable or unwritable"},
    {exit_code_of(core::ErrorCode::kFormat), "`disparity`, `measure`: a file present but not in its format"},
    {exit_code_of(core::ErrorCode::kSizeMismatch), "`disparity`, `measure`: images or calibration of sizes that do not fit"},
    {exit_code_of(core::ErrorCode::kInvalidArgument), "`disparity`, `measure`: an option outside its range"},
    {exit_code_of(core::ErrorCode::kNoTexture), "`disparity`, `measure`: too little valid disparity to stand behind a result"},
    {kExitConfig, "`run`, `check-config`: the configuration is refused (every key at fault is named)"},
    {kExitHardware, "`run`: a backend (camera, lines) could not be opened"},
    {kExitModbus, "`run`: the Modbus port could not be opened"},
    {kExitStore, "`run`: the data directory (parameter store, event log) cannot be used"},
    {kExitService, "`run`: the service port could not be opened"},
    {kExitSealedConfig, "`run`: the box is sealed and the configuration's metrological items (calibration, tare images, "
                        "camera, data directory, event log, seal key) differ from those it was sealed with (each named, and logged), "
                        "or its camera is the replay camera (refused by the box's firmware; `--version` says `sealed replay: refused`)"},
    {kExitRs485, "`run`: `modbus.rtu.rs485` is set and the serial driver refuses RS-485 mode (TIOCSRS485): the "
                 "transceiver's driver enable would never switch"},
    {kExitCamera, "`run`: the cameras gave no frame 5 captures in a row, each after the camera backend's own restart of "
                  "them: the process ends and systemd's `Restart=on-failure` starts it (and the camera stack) afresh"},
    {kExitReboot, "`run`: a restart was asked for over the service port (systemd's `Restart=on-failure` starts it again)"},
};

static_assert(kCameraFaultsToExit == 5, "kExitCodes says 5 captures in a row");

inline void print_exit_codes(std::ostream& out) {
  out << "| code | meaning |\n| --- | --- |\n";
  for (const auto& e : kExitCodes) out << "| " << e.code << " | " << e.meaning << " |\n";
}

}  // namespace sw::app
