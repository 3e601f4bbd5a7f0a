#include "sw/core/measure/materials.hpp"

#include <cmath>

#include "sw/core/image/error.hpp"

namespace sw::core {

const std::vector<Material>& default_materials() {
  // The weighing paper's three classes of concrete aggregate. Its own table
  // of densities was not available to us; these are loose bulk densities
  // of the usual ranges for such aggregates (EN 1097-3 / ASTM C29 loose
  // bulk density tests; typical published ranges: coarse gravel 1400-1600,
  // medium 1500-1650, fine sand 1450-1700 kg/m^3), taken at mid-range.
  // A plant sets its own from a weighed sample: --density or the parameter set.
  static const std::vector<Material> table = {
      {"coarse", 1500.0, "typical loose bulk density of coarse aggregate (EN 1097-3 / ASTM C29 range 1400-1600)", {}},
      {"medium", 1575.0, "typical loose bulk density of medium aggregate (EN 1097-3 / ASTM C29 range 1500-1650)", {}},
      {"fine", 1575.0, "typical loose bulk density of fine aggregate (EN 1097-3 / ASTM C29 range 1450-1700)", {}},
  };
  return table;
}

Material find_material(const std::string& name) {
  std::string known;
  for (const auto& m : default_materials()) {
    if (m.name == name) return m;
    known += (known.empty() ? "" : ", ") + m.name;
  }
  throw Error(ErrorCode::kInvalidArgument, "unknown material '" + name + "' (known: " + known + ")");
}

double porosity_correction(const std::vector<TsRule>& rules, double a, double p) {
  double wsum = 0, ysum = 0;
  for (const auto& r : rules) {
    const double za = (a - r.a_mean) / r.a_sigma, zp = (p - r.p_mean) / r.p_sigma;
    const double w = std::exp(-0.5 * (za * za + zp * zp));
    wsum += w;
    ysum += w * (r.c0 + r.ca * a + r.cp * p);
  }
  return wsum > 1e-12 ? ysum / wsum : 0.0;
}

MassResult mass_of(double volume_m3, const Material& m, const SurfaceBlocks* blocks) {
  MassResult r;
  if (blocks && !m.porosity.empty())
    r.correction = porosity_correction(m.porosity, blocks->mean_area_m2, blocks->mean_perimeter_m);
  r.mass_kg = volume_m3 * m.density_kg_m3 * (1.0 - r.correction);
  return r;
}

}  // namespace sw::core
