#pragma once
// libcamera backend of the camera pair,
// "libcamera:A,B[:exposure_us=N,gain=G,width=W,height=H,trigger_mode_file=PATH,fault_stop_at=N,fault_drop_at=N]"
// with A, B camera indices or ids as libcamera lists them (two different
// cameras). Built against libcamera 0.0.3 (Debian 12, the laptop) and 0.4
// (Debian 13, the box), whose calls used here are the same; tested against
// 0.4's virtual cameras (tests/e2e/test_virtual_camera.py). Each completion
// is matched to its request; a timeout, a cancelled request or a failed
// frame restarts both cameras (the capture reports it as a camera timeout,
// and the appliance ends the process after too many in a row).
// A test's faults at the Nth trigger: fault_stop_at=N stops the left camera
// before its request is queued, as the Raspberry Pi pipeline's own timeout
// stops it (libcamera refuses the request: both cameras are restarted and
// the request queued again); fault_drop_at=N leaves the left camera's
// completion unheard, as from a camera that stopped answering (the wait
// times out: the capture is a camera timeout, and both are restarted).
// External trigger: the IMX296 driver switches to trigger mode through its
// module parameter (`echo 1 > /sys/module/imx296/parameters/trigger_mode`
// on Raspberry Pi kernels), a system setting and not a libcamera control;
// each frame then exposes for the trigger pulse's low time + 14.26 us
// (Raspberry Pi documentation, "External Trigger on the GS Camera"). The
// backend refuses to start unless that parameter reads 1
// (trigger_mode_file=PATH names another file, for the tests); the package
// sets it at boot (packaging/stereoweigh-imx296.conf, modprobe.d).
#include <memory>
#include <string>

#include "sw/hal/camera.hpp"

namespace sw::hal {
inline constexpr const char* kTriggerModeFile = "/sys/module/imx296/parameters/trigger_mode";
std::unique_ptr<CameraPair> make_libcamera_pair(const std::string& spec, std::string& error);
}  // namespace sw::hal
