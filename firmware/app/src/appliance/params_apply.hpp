#pragma once
// Between parameter sets and the pieces they configure: the calibration,
// the measurer's settings, the materials, the capture timing. One place, so
// each schema field has one meaning in the firmware.
#include <string>

#include "appliance/capture.hpp"
#include "appliance/measurer.hpp"
#include "sw/core/geometry/calibration.hpp"
#include "sw/core/measure/materials.hpp"
#include "sw/service/param_set.hpp"

namespace sw::app {

[[nodiscard]] core::StereoCalibration calibration_of(const service::ParamSet& p);
[[nodiscard]] service::ParamSet with_calibration(service::ParamSet p, const core::StereoCalibration& c);
[[nodiscard]] MeasurerSettings measurer_settings_of(const service::ParamSet& p);
[[nodiscard]] CaptureParams capture_of(const service::ParamSet& p);
// Material 0..2 with the set's density (porosity rules from the default
// table); its source is the schema's citation while the density is the
// declared default, else the set.
[[nodiscard]] core::Material material_of(const service::ParamSet& p, int index);
// The index of a material name; throws core::Error(kInvalidArgument).
[[nodiscard]] int material_index(const std::string& name);
[[nodiscard]] const char* density_key(int index);
// Relations between fields the schema cannot state (roi corners, distance
// order, P2 >= P1); throws service::ServiceError(out_of_range).
void check_consistent(const service::ParamSet& p);
// True when the change needs a new measurer (and a new tare).
[[nodiscard]] bool changes_measuring(const service::ParamSet& a, const service::ParamSet& b);

}  // namespace sw::app
