#include "sw/core/stereo/postprocess.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "stereo/row_scan.hpp"

namespace sw::core {
namespace {
constexpr float kInvalid = std::numeric_limits<float>::infinity();

}  // namespace

int remove_speckles(Disparity& disp, int max_size, float max_diff) {
  const int W = disp.width(), H = disp.height();
  std::vector<int> label(static_cast<std::size_t>(W) * H, 0);
  std::vector<int> stack, members;
  int removed = 0, next = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i0 = static_cast<std::size_t>(y) * W + x;
      if (label[i0] != 0 || !std::isfinite(disp.at(x, y))) continue;
      label[i0] = ++next;
      stack.assign(1, static_cast<int>(i0));
      members.clear();
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        members.push_back(i);
        const int px = i % W, py = i / W;
        const float v = disp.at(px, py);
        const int nx[4] = {px - 1, px + 1, px, px};
        const int ny[4] = {py, py, py - 1, py + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || nx[k] >= W || ny[k] < 0 || ny[k] >= H) continue;
          const std::size_t j = static_cast<std::size_t>(ny[k]) * W + nx[k];
          const float u = disp.at(nx[k], ny[k]);
          if (label[j] == 0 && std::isfinite(u) && std::fabs(u - v) <= max_diff) {
            label[j] = next;
            stack.push_back(static_cast<int>(j));
          }
        }
      }
      if (static_cast<int>(members.size()) <= max_size) {
        for (int i : members) disp.at(i % W, i / W) = kInvalid;
        removed += static_cast<int>(members.size());
      }
    }
  return removed;
}

int fill_small_holes(Disparity& disp, int max_area, Gray8* filled) {
  const int W = disp.width(), H = disp.height();
  if (filled) filled->reset(W, H);  // zeroed
  // Regions are labelled by their row runs (maximal invalid intervals of a
  // row), joined with union-find where runs of adjacent rows share a column
  // (4-connected). A map has far fewer runs than invalid pixels (a blind
  // strip along the left border is one run a row), and a run lies in one
  // region, so the filling below decides once per run.
  struct Run {
    int y, x0, x1;  // [x0, x1)
  };
  std::vector<Run> runs;
  std::vector<int> row_first(static_cast<std::size_t>(H) + 1, 0);
  for (int y = 0; y < H; ++y) {
    row_first[static_cast<std::size_t>(y)] = static_cast<int>(runs.size());
    const float* row = disp.row(y);
    for (int x = row_scan::next_invalid(row, 0, W); x < W;) {
      const int e = row_scan::next_valid(row, x, W);
      runs.push_back({y, x, e});
      x = row_scan::next_invalid(row, e, W);
    }
  }
  row_first[static_cast<std::size_t>(H)] = static_cast<int>(runs.size());
  std::vector<int> parent(runs.size());
  for (std::size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto root = [&](int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
      parent[static_cast<std::size_t>(i)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
      i = parent[static_cast<std::size_t>(i)];
    }
    return i;
  };
  for (int y = 1; y < H; ++y) {
    // both rows' runs are sorted by x: walk them together
    int a = row_first[static_cast<std::size_t>(y) - 1];
    const int a_end = row_first[static_cast<std::size_t>(y)];
    int b = a_end;
    const int b_end = row_first[static_cast<std::size_t>(y) + 1];
    while (a < a_end && b < b_end) {
      const Run& ra = runs[static_cast<std::size_t>(a)];
      const Run& rb = runs[static_cast<std::size_t>(b)];
      if (ra.x0 < rb.x1 && rb.x0 < ra.x1) {
        const int pa = root(a), pb = root(b);
        if (pa != pb) parent[static_cast<std::size_t>(std::max(pa, pb))] = std::min(pa, pb);
      }
      if (ra.x1 < rb.x1)
        ++a;
      else
        ++b;
    }
  }
  std::vector<long> area(runs.size(), 0);
  std::vector<char> border(runs.size(), 0);
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Run& r = runs[i];
    const auto p = static_cast<std::size_t>(root(static_cast<int>(i)));
    area[p] += r.x1 - r.x0;
    if (r.y == 0 || r.y == H - 1 || r.x0 == 0 || r.x1 == W) border[p] = 1;
  }
  int count = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const Run& r = runs[i];
    const auto p = static_cast<std::size_t>(root(static_cast<int>(i)));
    if (border[p] || area[p] > max_area) continue;
    float* row = disp.row(r.y);
    // enclosed: valid pixels on both sides
    const float v = std::fmin(row[r.x0 - 1], row[r.x1]);
    for (int x = r.x0; x < r.x1; ++x) row[x] = v;
    count += r.x1 - r.x0;
    if (filled)
      for (int x = r.x0; x < r.x1; ++x) filled->at(x, r.y) = 1;
  }
  return count;
}

double flat_fraction(const Gray8& img, int rx, int ry, int x0, int y0, int x1, int y1, const Gray8* skip, Executor& ex) {
  const int W = img.width(), H = img.height();
  x0 = std::clamp(x0, 0, W);
  x1 = std::clamp(x1, x0, W);
  y0 = std::clamp(y0, 0, H);
  y1 = std::clamp(y1, y0, H);
  const int parts = std::max(1, std::min(ex.concurrency(), std::max(1, y1 - y0)));
  std::vector<long> flat(static_cast<std::size_t>(parts), 0), counted(flat.size(), 0);
  ex.run(parts, [&](int part) {
    const int ya = y0 + static_cast<int>(static_cast<long long>(y1 - y0) * part / parts);
    const int yb = y0 + static_cast<int>(static_cast<long long>(y1 - y0) * (part + 1) / parts);
    long f = 0, c = 0;
    for (int y = ya; y < yb; ++y) {
      const std::uint8_t* r = img.row(y);
      const std::uint8_t* sk = skip ? skip->row(y) : nullptr;
      for (int x = x0; x < x1; ++x) {
        if (sk && sk[x]) continue;
        ++c;
        const std::uint8_t g = r[x];
        // most pixels differ from a row neighbour: out at once
        if (r[std::max(0, x - 1)] != g || r[std::min(W - 1, x + 1)] != g) continue;
        bool one_level = true;
        for (int dy = -ry; dy <= ry && one_level; ++dy) {
          const std::uint8_t* q = img.row(std::clamp(y + dy, 0, H - 1));
          for (int dx = -rx; dx <= rx && one_level; ++dx) one_level = q[std::clamp(x + dx, 0, W - 1)] == g;
        }
        f += one_level ? 1 : 0;
      }
    }
    flat[static_cast<std::size_t>(part)] = f;
    counted[static_cast<std::size_t>(part)] = c;
  });
  long f = 0, c = 0;
  for (int k = 0; k < parts; ++k) {
    f += flat[static_cast<std::size_t>(k)];
    c += counted[static_cast<std::size_t>(k)];
  }
  return c > 0 ? static_cast<double>(f) / static_cast<double>(c) : 0.0;
}

}  // namespace sw::core
