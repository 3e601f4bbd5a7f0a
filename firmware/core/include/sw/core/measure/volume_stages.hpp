#pragma once
// The stages of measure_volume, each a function of its inputs so that each
// can be tested on its own (tests/unit/test_volume_stages.cpp). The order:
// reference, measurable area, excess over the reference, noise floor,
// region, fill, integral (+ prism), uncertainty, gates.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "sw/core/geometry/rectification.hpp"
#include "sw/core/image/plane.hpp"
#include "sw/core/measure/measurable.hpp"
#include "sw/core/measure/plane_fit.hpp"
#include "sw/core/util/executor.hpp"

namespace sw::core {

// Depth along each rectified ray (+inf unknown) from a disparity map.
[[nodiscard]] Plane<float> depth_from(const Disparity& d, double fb);

// The disparity excess of the load over the reference, fB/z_load - fB/z_ref
// (pixels; +inf where the load is unknown or the pixel not measurable),
// and its box mean over (2 r + 1)^2 pixels (+inf where fewer than half of
// the window is known). Sums in double, in a fixed order: the same bits on
// every platform.
struct Excess {
  Plane<float> raw, smooth;
};
[[nodiscard]] Excess excess_over_reference(const Plane<float>& z_load, const Plane<float>& z_ref, const Gray8& measurable,
                                           double fb, int radius, Executor* ex = nullptr);

// The scene's own noise floor, from its empty parts: the peak of the
// smoothed excess nearest zero is where the empty floor sits (offset, 0 on
// a consistent tare), and the spread below it, where no material can be,
// is the noise (robust sigma, 1.4826 x median absolute deviation of the
// values below the peak). No height of the material enters it.
struct NoiseFloor {
  double offset_px = 0;        // where the empty floor sits on the reference
  double sigma_px = 0;         // noise of the smoothed excess
  double sigma_raw_px = 0;     // noise of the per-pixel excess
  double empty_fraction = 0;   // measurable known pixels within 3 sigma of the offset
  double below_fraction = 0;   // measurable known pixels more than below_k sigma under it
  bool found = false;          // a peak within max_offset_px of zero
};
struct NoiseFloorParams {
  double search_px = 1.0;      // the empty floor is looked for within this of zero
  double bin_px = 0.005;       // histogram bin of the peak search
  double below_k = 8.0;        // "below the reference": further under the floor than this many sigma
  double min_sigma_px = 0.004; // a noise floor is never taken below this (quantisation of the refinement)
};
[[nodiscard]] NoiseFloor noise_floor(const Excess& e, const NoiseFloorParams& p);

// The empty floor's offset read again on the pixels more than `margin_px`
// from `region`. Where a wide skirt covers much of the view, the peak over
// the whole view sits on the skirt's low rings, not on the empty floor (a
// skirt 0.17 m wide over 88 % of a 2.3 m view: offset 0.075 px against
// the floor's own 0.003, and the skirt ended 3 mm high, 1.5 % of the
// volume short). Only the offset is read there (found false when fewer
// than min_share of the view's known pixels lie beyond); the deviations
// come from the lower half of the peak, which material never reaches.
[[nodiscard]] NoiseFloor noise_floor_beyond(const Excess& e, const Gray8& region, int margin_px, double min_share,
                                            const NoiseFloorParams& p);

// Material region: connected pixels whose smoothed excess is significant
// against the noise floor (above offset + low_k sigma), kept when they hold
// a seed (above offset + seed_k sigma) and at least min_px pixels; enclosed
// holes closed; `core` is that, and `region` too until grow_skirt adds
// the skirt's rings to it.
// A component that is false matches rather than material (a matcher's
// confident nonsense at a frame's corner, a strip that does not match) has
// pixels far under the reference, which material never has, and isolated
// spikes (a pixel more than a pixel of disparity off its 3 x 3 median; a
// stone's relief is a few tenths, and a step's median is on one side of it):
// one with more than false_share of such pixels (below offset - false_k
// sigma_raw, or spikes of false_jump_px) is dropped from the region and
// counted in `false_px`.
struct RegionParams {
  double low_k = 5.0, seed_k = 10.0;
  double false_k = 8.0, false_share = 0.05, false_jump_px = 1.0;
  double min_threshold_px = 0.02;  // never below the sub-pixel refinement's bias bound x 2
  int min_px = 64;
};
struct Region {
  Gray8 core, region;
  double low_px = 0, seed_px = 0;
  long core_px = 0, region_px = 0;
  long false_px = 0;  // pixels of components dropped as false matches
};
[[nodiscard]] Region find_region(const Excess& e, const NoiseFloor& nf, const RegionParams& p);

// The skirt: rings of one pixel around the core (8-connected, over
// measurable pixels only), read outwards. The first boundary_rings (the box
// mean's reach past the core's edge) are always added. Past them the rings
// are read in blocks of block_rings, and a block is added while its mean
// excess stands above the floor: mean - offset > z sigma_block,
// sigma_block = sigma_raw sqrt(corr^2 / n) (errors correlated over
// corr x corr pixels, n the block's known pixels). A block of ten thousand
// pixels resolves thousandths of a pixel where a single pixel resolves
// tenths, so a low skirt counts down to the scene's noise floor, whatever
// the pile's height. Blocks, not single rings: the threshold that drew the
// core's edge selected the noise of the next rings low, and on a 1.69 m rig
// their means fell to zero three rings out while the skirt went on for
// thirty; a ring-by-ring test ended the skirt there (1.5 % of the volume).
// `region` becomes the core with the boundary rings and the significant
// blocks.
struct SkirtParams {
  double z = 2.0;          // significance of a block's mean
  int boundary_rings = 3;  // MeasureParams::smooth_px: the box mean's reach (set by measure_volume)
  int block_rings = 7;     // rings tested together: the noise's correlation length
  int patience = 2;        // blocks in a row below significance end the skirt
  int max_rings = 400;
  int corr_px = 7;         // as MeasureParams::noise_corr_px
  // A block's mean must also exceed this: below the sub-pixel refinement's
  // bias bound a skirt cannot be told from the floor's own bias (blocks of
  // tens of thousands of pixels would otherwise grow over the whole floor).
  double min_mean_px = 0.01;
};
struct Skirt {
  int rings = 0;              // rings added: the boundary rings and the significant blocks'
  int blocks = 0;             // significant blocks
  double last_mean_px = 0;    // mean excess of the last significant block (above the offset)
  double decay_ratio = 0;     // ratio of successive significant blocks' means (0: fewer than two)
  long last_block_px = 0;     // known pixels of the last significant block (of the boundary rings when none)
  double detect_px = 0;       // what a block past it could hide: z sigma_block
};
[[nodiscard]] Skirt grow_skirt(const Excess& e, const NoiseFloor& nf, const Gray8& measurable, const SkirtParams& p,
                               Region& reg);

// Where the region's outline meets what the box cannot measure (the frame's
// edge, the unmeasured band): contact pixels of `core` with a 4-neighbour
// outside the measurable area, against all outline pixels.
struct Contact {
  long outline_px = 0, contact_px = 0;
  double contact_fraction() const { return outline_px ? static_cast<double>(contact_px) / static_cast<double>(outline_px) : 0.0; }
  std::vector<std::pair<int, int>> contact;  // the contact pixels (x, y)
  std::vector<std::pair<int, int>> outline;  // every outline pixel
};
[[nodiscard]] Contact region_contact(const Gray8& core, const Gray8& measurable);

// The skirt past the last significant block. Where the significant
// blocks' means decay geometrically (ratio r from block to block, at most
// kMaxDecayRatio), the tail is that sequence's remainder, m n r / (1 - r)
// (m the last block's mean, n its pixels) in pixel units at the camera's
// distance (dV/dd = z^4 / (f^3 B)): a known one-sided effect, so it is
// added to the volume (GUM: correct, then count the correction's
// uncertainty, half of it). Where no decay is measured, what the blocks
// under the detection limit that ended the skirt could hide is a bound.
// kMaxDecayRatio: a slower decay puts most of the tail more than ten
// blocks past the last one read, too far to extrapolate to (over 59 random
// scenes 0.8 left four wide skirts 0.2-0.5 % lower than 0.9 did, and 0.95
// changed nothing more).
inline constexpr double kMaxDecayRatio = 0.9;
struct SkirtTail {
  double correction_m3 = 0, standard_m3 = 0;
};
[[nodiscard]] SkirtTail skirt_tail(const Rectification& rect, const Skirt& sk, const SkirtParams& sp, double camera_height);

// The skirt past where its rings met the unmeasured area (the frame's
// edge, the band): each outline pixel of the region there that is not the
// core's carries on beyond it as the skirt decays, block to block by the
// measured ratio r, over b (1 / (1 - r) - 1/2) pixels (-b / ln r to
// O(1 - r), without libm) of its excess above the floor. A known one-sided
// effect like the tail, so corrected for and counted at half; where no
// decay is measured the slowest accepted one bounds it (uncertainty only).
// The excess is the smoothed one, summed signed (its noise averages over
// the edge; the sum is kept from going negative).
[[nodiscard]] SkirtTail skirt_past_unmeasured(const Rectification& rect, const Region& reg, const Gray8& measurable,
                                              const Excess& e, const NoiseFloor& nf, const Skirt& sk,
                                              const SkirtParams& sp, double camera_height);

// Standard uncertainties (m^3) of the volume, by component, and the
// expanded uncertainty U = 2 sqrt(sum u^2) (GUM, k = 2).
struct Uncertainty {
  std::vector<std::pair<std::string, double>> components;
  double expanded_m3 = 0;
};
void add_component(Uncertainty& u, const std::string& name, double standard_m3);

// Why a result is not published as valid: each reason a bit.
enum Inconsistency : std::uint32_t {
  kUnmeasuredContact = 1u << 0,   // the region reaches the unmeasured area or the frame's edge
  kPrismDisagrees = 1u << 1,      // grid integral and prism sum beyond their combined uncertainty
  kFloorOffset = 1u << 2,         // the empty floor is not on the reference (tare from another scene, moved box)
  kNoEmptyFloor = 1u << 3,        // no empty floor in view to check the reference against
  kBelowReference = 1u << 4,      // surface under the reference: false matches
  kNoisy = 1u << 5,               // the scene's noise floor is beyond what the box stands behind
  kCameraHeight = 1u << 6,        // the reference's distance disagrees with the declared mount
  kUnmeasuredChanged = 1u << 7,   // the unmeasured area inside the view changed since the tare
};

// What the matcher says in the unmeasured area is never measured, but it is
// evidence: where the left view shows the scene and the right one cannot,
// tare and load still give the same (false) matches while nothing there
// changes. The share of such pixels whose disparity changed by more than
// `change_px` (or became unknown, or known) since the tare: material may
// lie where the box cannot measure. Returned: the largest compact blob of
// change (most of every 15 x 15 window around it changed) as a share of the
// frame; scattered false matches make none.
// The same evidence from the rectified left images where the matcher has
// none (the band's pixels are mostly unknown in both maps: nothing there
// matches): pixels whose grey level changed since the tare by more than
// max(kMinGreyChange, 4 x the median change over the measurable area, which
// is mostly empty floor and follows a change of the light), largest compact
// blob as a share of the frame.
inline constexpr int kMinGreyChange = 12;
[[nodiscard]] double unmeasured_image_change(const Gray8& tare_left, const Gray8& load_left, const Gray8& measurable,
                                             const Gray8& outside_left);

[[nodiscard]] double unmeasured_change(const Disparity& tare, const Disparity& load, const Gray8& measurable,
                                       const Gray8& outside_left, double change_px);
struct ReasonText {
  Inconsistency bit;
  const char* name;
  const char* text;
};
// One row per bit, in bit order (names for the JSON, the event log and the docs).
[[nodiscard]] const std::vector<ReasonText>& inconsistency_table();
[[nodiscard]] std::vector<std::string> reason_names(std::uint32_t bits);

}  // namespace sw::core
