#pragma once
// Materials and mass: mass = volume x bulk density x (1 - porosity correction).
#include <string>
#include <vector>

namespace sw::core {

// First-order Takagi-Sugeno system of the weighing paper: inputs are the
// mean area A (m^2) and mean perimeter P (m) of the surface blocks found by a
// watershed segmentation; each rule has Gaussian memberships in A and P and
// a linear consequent c0 + cA A + cP P; the output (a porosity correction,
// a fraction) is the membership-weighted mean of the consequents.
struct TsRule {
  double a_mean, a_sigma, p_mean, p_sigma;  // memberships
  double c0, ca, cp;                        // consequent
};

struct Material {
  std::string name;
  double density_kg_m3 = 0;
  std::string source;          // where the density comes from
  std::vector<TsRule> porosity;  // empty: no correction
};

// The known materials, without their densities (settings of the parameter
// set). Throws Error(kInvalidArgument) naming the known materials for an
// unknown name.
[[nodiscard]] const std::vector<Material>& default_materials();
[[nodiscard]] Material find_material(const std::string& name);

// Evaluates the rule table; 0 when it is empty or no rule fires.
[[nodiscard]] double porosity_correction(const std::vector<TsRule>& rules, double area_m2, double perimeter_m);

struct SurfaceBlocks {
  double mean_area_m2 = 0, mean_perimeter_m = 0;
};

struct MassResult {
  double mass_kg = 0;
  double correction = 0;  // the porosity correction applied (fraction)
};

// `blocks` may be null (no porosity correction then).
[[nodiscard]] MassResult mass_of(double volume_m3, const Material& m, const SurfaceBlocks* blocks);

}  // namespace sw::core
