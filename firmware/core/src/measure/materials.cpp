#include "sw/core/measure/materials.hpp"

#include <cmath>

#include "sw/core/error.hpp"

namespace sw::core {

const std::vector<Material>& default_materials() {
  // The weighing paper's three classes of concrete aggregate, in the order
  // of the Modbus material register (0, 1, 2). Their densities are settings,
  // not constants: the parameter set's materials.*_kg_m3, whose defaults and
  // sources are declared once in param_schema.json; a caller fills them in.
  static const std::vector<Material> table = {
      {"coarse", 0.0, "", {}},
      {"medium", 0.0, "", {}},
      {"fine", 0.0, "", {}},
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
