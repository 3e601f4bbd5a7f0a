// The per-row loops of the photometric refinement (refine.cpp), written once
// with Highway and dispatched per row. Every lane computes exactly what the
// scalar twin computes for its pixel: the same operations in the same order,
// no fused multiply-add, and gathers are plain loads, so the refined map has
// the same bits on every target and on aarch64 (tests/unit/test_refine.cpp
// holds the two together on every runnable target).
#include "stereo/refine_rows.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "stereo/refine_rows.cpp"
#include <hwy/foreach_target.h>  // IWYU pragma: keep
#include <hwy/highway.h>

#if HWY_ONCE
namespace sw::core::refine_rows {

namespace {
// Catmull-Rom cubic interpolation along a row at position u, with its
// derivative: the value and slope of the same interpolant, so Gauss-Newton
// sees a consistent model. Its position error is far below that of linear
// interpolation (Keys 1981), which is what biased the first version of this
// stage. Rows carry 2 replicated pixels on each side.
struct Sample {
  float v, dv;
};
inline Sample cubic(const float* row, int w, float u) {
  u = std::clamp(u, 0.0f, static_cast<float>(w - 1));
  const int i = std::min(static_cast<int>(u), w - 2 < 0 ? 0 : w - 2);
  const float t = u - static_cast<float>(i);
  const float p0 = row[i - 1], p1 = row[i], p2 = row[i + 1], p3 = row[i + 2];
  const float a = -0.5f * p0 + 1.5f * p1 - 1.5f * p2 + 0.5f * p3;
  const float b = p0 - 2.5f * p1 + 2.0f * p2 - 0.5f * p3;
  const float c = -0.5f * p0 + 0.5f * p2;
  return {((a * t + b) * t + c) * t + p1, (3.0f * a * t + 2.0f * b) * t + c};
}
}  // namespace

void terms_scalar(const float* il, const float* ir, int w, int x0, int x1, const float* d, const std::uint8_t* use,
                  float* rj, float* jj, float* jjd) {
  for (int x = x0; x < x1; ++x) {
    if (!use[x]) {
      rj[x] = jj[x] = jjd[x] = 0.0f;
      continue;
    }
    const Sample s = cubic(ir, w, static_cast<float>(x) - d[x]);
    const float res = il[x] - s.v;
    rj[x] = res * s.dv;
    jj[x] = s.dv * s.dv;
    jjd[x] = jj[x] * d[x];
  }
}

void window_sum_scalar(const float* in, int r, int x0, int x1, float* out) {
  for (int x = x0; x < x1; ++x) {
    float s = in[x];
    for (int k = 1; k <= 2 * r; ++k) s += in[x + k];
    out[x] = s;
  }
}

void sum_rows_scalar(const float* const* rows, int n, int x0, int x1, float* out) {
  for (int x = x0; x < x1; ++x) {
    float s = rows[0][x];
    for (int k = 1; k < n; ++k) s += rows[k][x];
    out[x] = s;
  }
}

void update_scalar(const Update& u, int x0, int x1) {
  for (int x = x0; x < x1; ++x) {
    float v = u.din[x];
    if (u.use[x] && u.jj[x] >= u.min_hessian)
      v = std::clamp((u.jjd[x] - u.rj[x]) / u.jj[x], u.start[x] - u.max_step, u.start[x] + u.max_step);
    u.dout[x] = v;
  }
}

void edges_scalar(const float* up, const float* d, const float* dn, int w, int x0, int x1, float step,
                  std::uint8_t* use) {
  // |e - v| <= step is false for an invalid (+inf) neighbour too
  auto near = [](float e, float v, float s) { return std::fabs(e - v) <= s ? 1 : 0; };
  for (int x = x0; x < x1; ++x) {
    const int xl = std::max(0, x - 1), xr = std::min(w - 1, x + 1);
    const float v = d[x];
    const int ok = near(d[xl], v, step) & near(d[xr], v, step) & near(up[x], v, step) & near(dn[x], v, step) &
                   near(up[xl], v, 2 * step) & near(up[xr], v, 2 * step) & near(dn[xl], v, 2 * step) &
                   near(dn[xr], v, 2 * step);
    use[x] = static_cast<std::uint8_t>(ok & (v != std::numeric_limits<float>::infinity() ? 1 : 0));
  }
}

void smooth_along_scalar(const std::uint8_t* in, int x0, int x1, std::uint16_t* out) {
  for (int x = x0; x < x1; ++x)
    out[x] = static_cast<std::uint16_t>(in[x - 2] + 4 * in[x - 1] + 6 * in[x] + 4 * in[x + 1] + in[x + 2]);
}

void smooth_down_scalar(const std::uint16_t* const* rows, int x0, int x1, float offset, float scale, float* out) {
  const std::uint16_t *a = rows[0], *b = rows[1], *c = rows[2], *d = rows[3], *e = rows[4];
  for (int x = x0; x < x1; ++x) {
    const int s = a[x] + 4 * b[x] + 6 * c[x] + 4 * d[x] + e[x];
    out[x] = (static_cast<float>(s) - offset) * scale;
  }
}

void local_frame_scalar(const std::int32_t* h1, const std::int32_t* h2, int x0, int x1, float inv_n, float min_sd,
                        float* out) {
  for (int x = x0; x < x1; ++x) {
    const float m = static_cast<float>(h1[x]) * inv_n;
    const float v = static_cast<float>(h2[x]) * inv_n - m * m;
    const float sd = std::max(std::sqrt(std::max(v, 0.0f)), min_sd);
    out[x] = (out[x] - 256.0f * m) / (256.0f * sd);
  }
}

}  // namespace sw::core::refine_rows
#endif  // HWY_ONCE

HWY_BEFORE_NAMESPACE();
namespace sw::core::refine_rows::HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;
using DF = hn::ScalableTag<float>;
using DI = hn::RebindToSigned<DF>;

// The lanes of `use` (bytes) that are set, as a float mask.
HWY_INLINE hn::Mask<DF> UseMask(DF df, const std::uint8_t* use) {
  const DI di;
  const hn::Rebind<std::uint8_t, DI> d8;
  const auto u = hn::PromoteTo(di, hn::LoadU(d8, use));
  return hn::RebindMask(df, hn::Gt(u, hn::Zero(di)));
}

// std::clamp(v, lo, hi) lane by lane, with its exact answers (Min/Max would
// pick a different zero where v and a bound are zeros of opposite sign).
template <class V>
HWY_INLINE V ClampLikeStd(V v, V lo, V hi) {
  return hn::IfThenElse(hn::Lt(v, lo), lo, hn::IfThenElse(hn::Lt(hi, v), hi, v));
}

void Terms(const float* il, const float* ir, int w, const float* d, const std::uint8_t* use, float* rj, float* jj,
           float* jjd) {
  const DF df;
  const DI di;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto hi = hn::Set(df, static_cast<float>(w - 1));
  const auto imax = hn::Set(di, w - 2 < 0 ? 0 : w - 2);
  const auto m05 = hn::Set(df, -0.5f), p05 = hn::Set(df, 0.5f), p15 = hn::Set(df, 1.5f);
  const auto p25 = hn::Set(df, 2.5f), two = hn::Set(df, 2.0f), three = hn::Set(df, 3.0f);
  // Two passes over the row's whole vectors. Where each lane samples, and
  // whether its vector's taps are contiguous, is a chain of some twenty
  // cycles through a reduction across lanes, and the taps' loads wait for
  // it: in one pass, the cubic behind them filled the scheduler and the
  // loop ran at a vector per ~50 cycles. The first pass keeps t and i in rj
  // and jj and in jjd the vector's least i - lane where its taps are
  // contiguous, else kGather; the second reads them back before it writes
  // the terms over them.
  constexpr std::int32_t kGather = std::numeric_limits<std::int32_t>::min();
  // (A row of one pixel has i = 0 and replicated pixels to 2 only, short
  // of the blend's load at i + 3: the scalar twin takes it.)
  const int xv = w < 2 ? 0 : w - w % N;
  auto xs = hn::ConvertTo(df, hn::Iota(di, 0));
  const auto step = hn::Set(df, static_cast<float>(N));
  for (int x = 0; x < xv; x += N, xs = hn::Add(xs, step)) {
    const auto u = ClampLikeStd(hn::Sub(xs, hn::LoadU(df, d + x)), hn::Zero(df), hi);
    const auto i = hn::Min(hn::ConvertTo(di, u), imax);
    hn::StoreU(hn::Sub(u, hn::ConvertTo(df, i)), df, rj + x);
    hn::StoreU(hn::BitCast(df, i), df, jj + x);
    // The four taps of each lane. A smooth disparity moves i by one per
    // lane, give or take one step: i - lane takes one value mn or two, mn
    // and mn + 1, and contiguous loads (blended by lane) read what the
    // gathers would; gathers cost more (measured in docs/disparity.md). The
    // rows' replicated pixels cover the loads' reach (i - 2 .. i + 3).
    const auto rel = hn::Sub(i, hn::Iota(di, 0));
    const std::int32_t mn = hn::GetLane(hn::MinOfLanes(di, rel)), mx = hn::GetLane(hn::MaxOfLanes(di, rel));
    const std::int32_t at = mx <= mn + 1 ? mn : kGather;
    std::memcpy(jjd + x, &at, sizeof at);
  }
  for (int x = 0; x < xv; x += N) {
    std::int32_t mn;
    std::memcpy(&mn, jjd + x, sizeof mn);
    const auto t = hn::LoadU(df, rj + x);
    const auto i = hn::BitCast(di, hn::LoadU(df, jj + x));
    hn::Vec<DF> q0, q1, q2, q3;
    if (mn != kGather) {
      const float* base = ir + mn - 1;
      q0 = hn::LoadU(df, base);
      q1 = hn::LoadU(df, base + 1);
      q2 = hn::LoadU(df, base + 2);
      q3 = hn::LoadU(df, base + 3);
      // the lanes at mn + 1 read one further (none where all are at mn:
      // blending always is cheaper than a branch the data decides)
      const auto up = hn::RebindMask(df, hn::Gt(hn::Sub(i, hn::Iota(di, 0)), hn::Set(di, mn)));
      q0 = hn::IfThenElse(up, q1, q0);
      q1 = hn::IfThenElse(up, q2, q1);
      q2 = hn::IfThenElse(up, q3, q2);
      q3 = hn::IfThenElse(up, hn::LoadU(df, base + 4), q3);
    } else {
      q0 = hn::GatherIndex(df, ir - 1, i);
      q1 = hn::GatherIndex(df, ir, i);
      q2 = hn::GatherIndex(df, ir + 1, i);
      q3 = hn::GatherIndex(df, ir + 2, i);
    }
    const auto a = hn::Add(hn::Sub(hn::Add(hn::Mul(m05, q0), hn::Mul(p15, q1)), hn::Mul(p15, q2)), hn::Mul(p05, q3));
    const auto b = hn::Sub(hn::Add(hn::Sub(q0, hn::Mul(p25, q1)), hn::Mul(two, q2)), hn::Mul(p05, q3));
    const auto c = hn::Add(hn::Mul(m05, q0), hn::Mul(p05, q2));
    const auto v = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::Add(hn::Mul(a, t), b), t), c), t), q1);
    const auto slope = hn::Add(hn::Mul(hn::Add(hn::Mul(hn::Mul(three, a), t), hn::Mul(two, b)), t), c);
    const auto res = hn::Sub(hn::LoadU(df, il + x), v);
    const auto m = UseMask(df, use + x);
    const auto vjj = hn::Mul(slope, slope);
    hn::StoreU(hn::IfThenElseZero(m, hn::Mul(res, slope)), df, rj + x);
    hn::StoreU(hn::IfThenElseZero(m, vjj), df, jj + x);
    hn::StoreU(hn::IfThenElseZero(m, hn::Mul(vjj, hn::LoadU(df, d + x))), df, jjd + x);
  }
  terms_scalar(il, ir, w, xv, w, d, use, rj, jj, jjd);
}

// The window and row sums add their terms one after the other (a fixed
// order, for the bits), a chain of dependent additions per vector: four
// vectors at a time keep four chains in flight.
void WindowSum(const float* in, int w, int r, float* out) {
  const DF df;
  const int N = static_cast<int>(hn::Lanes(df));
  int x = 0;
  for (; x + 4 * N <= w; x += 4 * N) {
    auto s0 = hn::LoadU(df, in + x), s1 = hn::LoadU(df, in + x + N);
    auto s2 = hn::LoadU(df, in + x + 2 * N), s3 = hn::LoadU(df, in + x + 3 * N);
    for (int k = 1; k <= 2 * r; ++k) {
      s0 = hn::Add(s0, hn::LoadU(df, in + x + k));
      s1 = hn::Add(s1, hn::LoadU(df, in + x + N + k));
      s2 = hn::Add(s2, hn::LoadU(df, in + x + 2 * N + k));
      s3 = hn::Add(s3, hn::LoadU(df, in + x + 3 * N + k));
    }
    hn::StoreU(s0, df, out + x);
    hn::StoreU(s1, df, out + x + N);
    hn::StoreU(s2, df, out + x + 2 * N);
    hn::StoreU(s3, df, out + x + 3 * N);
  }
  for (; x + N <= w; x += N) {
    auto s = hn::LoadU(df, in + x);
    for (int k = 1; k <= 2 * r; ++k) s = hn::Add(s, hn::LoadU(df, in + x + k));
    hn::StoreU(s, df, out + x);
  }
  window_sum_scalar(in, r, x, w, out);
}

void SumRows(const float* const* rows, int n, int w, float* out) {
  const DF df;
  const int N = static_cast<int>(hn::Lanes(df));
  int x = 0;
  for (; x + 4 * N <= w; x += 4 * N) {  // four chains in flight (see WindowSum)
    auto s0 = hn::LoadU(df, rows[0] + x), s1 = hn::LoadU(df, rows[0] + x + N);
    auto s2 = hn::LoadU(df, rows[0] + x + 2 * N), s3 = hn::LoadU(df, rows[0] + x + 3 * N);
    for (int k = 1; k < n; ++k) {
      const float* row = rows[k] + x;
      s0 = hn::Add(s0, hn::LoadU(df, row));
      s1 = hn::Add(s1, hn::LoadU(df, row + N));
      s2 = hn::Add(s2, hn::LoadU(df, row + 2 * N));
      s3 = hn::Add(s3, hn::LoadU(df, row + 3 * N));
    }
    hn::StoreU(s0, df, out + x);
    hn::StoreU(s1, df, out + x + N);
    hn::StoreU(s2, df, out + x + 2 * N);
    hn::StoreU(s3, df, out + x + 3 * N);
  }
  for (; x + N <= w; x += N) {
    auto s = hn::LoadU(df, rows[0] + x);
    for (int k = 1; k < n; ++k) s = hn::Add(s, hn::LoadU(df, rows[k] + x));
    hn::StoreU(s, df, out + x);
  }
  sum_rows_scalar(rows, n, x, w, out);
}

void UpdateRow(const Update& u, int w) {
  const DF df;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto minh = hn::Set(df, u.min_hessian), step = hn::Set(df, u.max_step);
  int x = 0;
  for (; x + N <= w; x += N) {
    const auto jj = hn::LoadU(df, u.jj + x);
    const auto st = hn::LoadU(df, u.start + x);
    const auto q = hn::Div(hn::Sub(hn::LoadU(df, u.jjd + x), hn::LoadU(df, u.rj + x)), jj);
    const auto v = ClampLikeStd(q, hn::Sub(st, step), hn::Add(st, step));
    const auto m = hn::And(UseMask(df, u.use + x), hn::Ge(jj, minh));
    hn::StoreU(hn::IfThenElse(m, v, hn::LoadU(df, u.din + x)), df, u.dout + x);
  }
  update_scalar(u, x, w);
}

void Edges(const float* up, const float* d, const float* dn, int w, float step, std::uint8_t* use) {
  const DF df;
  const DI di;
  const hn::Rebind<std::uint8_t, DI> d8;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto s1 = hn::Set(df, step), s2 = hn::Set(df, 2 * step);
  const auto inf = hn::Set(df, std::numeric_limits<float>::infinity());
  auto near = [&](const float* p, hn::Vec<DF> v, hn::Vec<DF> s) { return hn::Le(hn::Abs(hn::Sub(hn::LoadU(df, p), v)), s); };
  auto edges_at = [&](int x) {
    const auto v = hn::LoadU(df, d + x);
    auto ok = hn::And(near(d + x - 1, v, s1), near(d + x + 1, v, s1));
    ok = hn::And(ok, hn::And(near(up + x, v, s1), near(dn + x, v, s1)));
    ok = hn::And(ok, hn::And(near(up + x - 1, v, s2), near(up + x + 1, v, s2)));
    ok = hn::And(ok, hn::And(near(dn + x - 1, v, s2), near(dn + x + 1, v, s2)));
    ok = hn::And(ok, hn::Lt(v, inf));
    const auto one = hn::IfThenElseZero(hn::RebindMask(di, ok), hn::Set(di, 1));
    hn::StoreU(hn::DemoteTo(d8, one), d8, use + x);
  };
  int x = 1;
  edges_scalar(up, d, dn, w, 0, std::min(1, w), step, use);
  for (; x + N <= w - 1; x += N) edges_at(x);
  // The interior's last partial vector: a whole one ending where the
  // interior ends, writing the overlap again with the same values.
  if (x < w - 1 && w - 1 - N >= 1) {
    edges_at(w - 1 - N);
    x = w - 1;
  }
  edges_scalar(up, d, dn, w, std::max(x, std::min(1, w)), w, step, use);
}

void SmoothAlong(const std::uint8_t* in, int w, std::uint16_t* out) {
  const hn::ScalableTag<std::uint16_t> d16;
  const hn::Rebind<std::uint8_t, decltype(d16)> d8;
  const int N = static_cast<int>(hn::Lanes(d16));
  auto at = [&](int x) { return hn::PromoteTo(d16, hn::LoadU(d8, in + x)); };
  int x = 0;
  for (; x + N <= w; x += N) {
    const auto c = at(x);
    auto s = hn::Add(at(x - 2), at(x + 2));
    s = hn::Add(s, hn::ShiftLeft<2>(hn::Add(at(x - 1), at(x + 1))));
    s = hn::Add(s, hn::Add(hn::ShiftLeft<2>(c), hn::ShiftLeft<1>(c)));
    hn::StoreU(s, d16, out + x);
  }
  smooth_along_scalar(in, x, w, out);
}

void SmoothDown(const std::uint16_t* const* rows, int w, float offset, float scale, float* out) {
  const DF df;
  const DI di;
  const hn::Rebind<std::uint32_t, DF> d32;
  const hn::Rebind<std::uint16_t, DF> d16;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto off = hn::Set(df, offset), sc = hn::Set(df, scale);
  auto at = [&](int k, int x) { return hn::PromoteTo(d32, hn::LoadU(d16, rows[k] + x)); };
  int x = 0;
  for (; x + N <= w; x += N) {
    const auto c = at(2, x);
    auto s = hn::Add(at(0, x), at(4, x));
    s = hn::Add(s, hn::ShiftLeft<2>(hn::Add(at(1, x), at(3, x))));
    s = hn::Add(s, hn::Add(hn::ShiftLeft<2>(c), hn::ShiftLeft<1>(c)));
    const auto f = hn::ConvertTo(df, hn::BitCast(di, s));  // s < 2^16: exact
    hn::StoreU(hn::Mul(hn::Sub(f, off), sc), df, out + x);
  }
  smooth_down_scalar(rows, x, w, offset, scale, out);
}

void LocalFrame(const std::int32_t* h1, const std::int32_t* h2, int w, float inv_n, float min_sd, float* out) {
  const DF df;
  const DI di;
  const int N = static_cast<int>(hn::Lanes(df));
  const auto vn = hn::Set(df, inv_n), vmin = hn::Set(df, min_sd), k256 = hn::Set(df, 256.0f), zero = hn::Zero(df);
  int x = 0;
  for (; x + N <= w; x += N) {
    const auto m = hn::Mul(hn::ConvertTo(df, hn::LoadU(di, h1 + x)), vn);
    const auto v = hn::Sub(hn::Mul(hn::ConvertTo(df, hn::LoadU(di, h2 + x)), vn), hn::Mul(m, m));
    const auto sd = hn::Max(hn::Sqrt(hn::Max(v, zero)), vmin);
    hn::StoreU(hn::Div(hn::Sub(hn::LoadU(df, out + x), hn::Mul(k256, m)), hn::Mul(k256, sd)), df, out + x);
  }
  local_frame_scalar(h1, h2, x, w, inv_n, min_sd, out);
}

}  // namespace sw::core::refine_rows::HWY_NAMESPACE
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace sw::core::refine_rows {
HWY_EXPORT(Terms);
HWY_EXPORT(WindowSum);
HWY_EXPORT(SumRows);
HWY_EXPORT(UpdateRow);
HWY_EXPORT(Edges);
HWY_EXPORT(SmoothAlong);
HWY_EXPORT(SmoothDown);
HWY_EXPORT(LocalFrame);

void terms(const float* il, const float* ir, int w, const float* d, const std::uint8_t* use, float* rj, float* jj,
           float* jjd) {
  HWY_DYNAMIC_DISPATCH(Terms)(il, ir, w, d, use, rj, jj, jjd);
}
void window_sum(const float* in, int w, int r, float* out) { HWY_DYNAMIC_DISPATCH(WindowSum)(in, w, r, out); }
void sum_rows(const float* const* rows, int n, int w, float* out) { HWY_DYNAMIC_DISPATCH(SumRows)(rows, n, w, out); }
void update_row(const Update& u, int w) { HWY_DYNAMIC_DISPATCH(UpdateRow)(u, w); }
void edges(const float* up, const float* d, const float* dn, int w, float step, std::uint8_t* use) {
  HWY_DYNAMIC_DISPATCH(Edges)(up, d, dn, w, step, use);
}
void smooth_along(const std::uint8_t* in, int w, std::uint16_t* out) { HWY_DYNAMIC_DISPATCH(SmoothAlong)(in, w, out); }
void smooth_down(const std::uint16_t* const* rows, int w, float offset, float scale, float* out) {
  HWY_DYNAMIC_DISPATCH(SmoothDown)(rows, w, offset, scale, out);
}
void local_frame(const std::int32_t* h1, const std::int32_t* h2, int w, float inv_n, float min_sd, float* out) {
  HWY_DYNAMIC_DISPATCH(LocalFrame)(h1, h2, w, inv_n, min_sd, out);
}
}  // namespace sw::core::refine_rows
#endif
