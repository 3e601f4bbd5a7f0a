// Mass and the porosity rule table, on constructed inputs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "sw/core/error.hpp"
#include "sw/core/measure/materials.hpp"
#include "sw/core/measure/survey.hpp"
#include "sw/core/measure/volume.hpp"

namespace sw::core {
namespace {

// The Modbus material register's order: 0 coarse, 1 medium, 2 fine.
TEST(Materials, TheThreeClassesAreKnownInRegisterOrderAndUnknownNamesAreRefused) {
  ASSERT_EQ(default_materials().size(), 3u);
  EXPECT_EQ(default_materials()[0].name, "coarse");
  EXPECT_EQ(default_materials()[2].name, "fine");
  EXPECT_EQ(find_material("medium").name, "medium");
  EXPECT_THROW((void)find_material("unobtainium"), Error);
}

TEST(Materials, MassIsVolumeTimesDensityWithoutCorrection) {
  Material m = find_material("coarse");
  m.density_kg_m3 = 1537.5;
  EXPECT_DOUBLE_EQ(mass_of(0.25, m, nullptr).mass_kg, 0.25 * m.density_kg_m3);
  SurfaceBlocks b{0.001, 0.1};
  EXPECT_DOUBLE_EQ(mass_of(0.25, m, &b).mass_kg, 0.25 * m.density_kg_m3);  // no rules: no correction
}

// Two rules: "small blocks" (A ~ 1 cm^2, P ~ 4 cm) -> correction 0.10,
// "large blocks" (A ~ 16 cm^2, P ~ 16 cm) -> 0.02 + 10 * A.
Material with_rules() {
  Material m{"test", 2000.0, "constructed", {}};
  m.porosity = {{1e-4, 4e-4, 0.04, 0.04, 0.10, 0.0, 0.0}, {16e-4, 4e-4, 0.16, 0.04, 0.02, 10.0, 0.0}};
  return m;
}

TEST(Porosity, EachRuleGovernsItsOwnRegionAndTheyBlendBetween) {
  const Material m = with_rules();
  // at the centre of rule 1 the other rule weighs e^-11.5 ~ 1e-5 of it
  EXPECT_NEAR(porosity_correction(m.porosity, 1e-4, 0.04), 0.10, 1e-5);
  // at the centre of rule 2: its linear consequent 0.02 + 10 * 16e-4
  EXPECT_NEAR(porosity_correction(m.porosity, 16e-4, 0.16), 0.02 + 10 * 16e-4, 1e-5);
  // half way both rules weigh the same: the mean of the two consequents
  EXPECT_NEAR(porosity_correction(m.porosity, 8.5e-4, 0.10), 0.5 * (0.10 + 0.02 + 10 * 8.5e-4), 1e-12);
  // far from every rule nothing fires (weights underflow): no correction
  EXPECT_EQ(porosity_correction(m.porosity, 1.0, 100.0), 0.0);
}

TEST(Porosity, MassAppliesTheCorrection) {
  const Material m = with_rules();
  SurfaceBlocks small{1e-4, 0.04};
  const MassResult r = mass_of(0.5, m, &small);
  EXPECT_NEAR(r.correction, 0.10, 1e-5);
  EXPECT_DOUBLE_EQ(r.mass_kg, 0.5 * 2000.0 * (1.0 - r.correction));
}

TEST(Measure, OtsuSplitsTwoClusters) {
  std::vector<float> v;
  for (int i = 0; i < 1000; ++i) v.push_back(0.001f * static_cast<float>(i % 7));        // floor, 0..6 mm
  for (int i = 0; i < 300; ++i) v.push_back(0.080f + 0.001f * static_cast<float>(i % 9)); // material 80..88 mm
  const double t = otsu_threshold(v, 0.0, 0.1);
  EXPECT_GT(t, 0.006);
  EXPECT_LT(t, 0.080);
}

TEST(Measure, FillInvalidInterpolatesAHoleInALinearRamp) {
  Plane<float> m(32, 16);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x) m.at(x, y) = 2.0f + 0.1f * static_cast<float>(x);
  for (int y = 6; y < 10; ++y)
    for (int x = 12; x < 18; ++x) m.at(x, y) = std::numeric_limits<float>::infinity();
  fill_invalid(m);
  for (int y = 6; y < 10; ++y)
    for (int x = 12; x < 18; ++x) EXPECT_NEAR(m.at(x, y), 2.0f + 0.1f * static_cast<float>(x), 0.25f) << x << "," << y;
}

}  // namespace
}  // namespace sw::core

TEST(SphereFit, RecoversAKnownSphereFromACapWithNoise) {
  std::mt19937 rng(4);
  std::normal_distribution<double> noise(0.0, 0.0005);
  std::uniform_real_distribution<double> u(0, 1);
  const Eigen::Vector3d c(0.05, -0.02, 0.8);
  const double r = 0.1;
  std::vector<Eigen::Vector3d> cap, exact;
  for (int i = 0; i < 5000; ++i) {
    // the cap facing the camera (z < centre): polar angle up to 60 degrees
    const double th = std::acos(1 - u(rng) * 0.5), ph = 2 * M_PI * u(rng);
    const Eigen::Vector3d d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th));
    exact.push_back(c + r * d);
    cap.push_back(c + (r + noise(rng)) * d);
  }
  const auto e = sw::core::fit_sphere(exact);
  EXPECT_NEAR(e.radius_m, r, 1e-9);
  EXPECT_NEAR((e.centre - c).norm(), 0, 1e-9);
  const auto f = sw::core::fit_sphere(cap);
  EXPECT_NEAR(f.radius_m, r, 2e-4);  // 0.2 % from a 60-degree cap with 0.5 mm noise
  EXPECT_NEAR(f.rms_m, 0.0005, 0.0001);
  EXPECT_THROW((void)sw::core::fit_sphere({c, c, c}), sw::core::Error);
}
