#include "sw/core/stereo/postprocess.hpp"

#include <cmath>
#include <cstdlib>
#include <memory>
#include <new>
#include <limits>
#include <vector>

namespace sw::core {
namespace {
constexpr float kInvalid = std::numeric_limits<float>::infinity();
}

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
  if (filled) {
    filled->reset(W, H);
    filled->fill(0);
  }
  // Label invalid regions (4-connected); keep the small enclosed ones.
  // Labels start at 1; the array comes zeroed from calloc, so only the pages
  // around invalid pixels are ever touched (most of a map is valid).
  const std::unique_ptr<int[], decltype(&std::free)> label_mem(
      static_cast<int*>(std::calloc(static_cast<std::size_t>(W) * H, sizeof(int))), &std::free);
  if (!label_mem) throw std::bad_alloc();
  int* label = label_mem.get();
  std::vector<char> fillable(1, 0);
  std::vector<int> stack;
  int regions = 1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const std::size_t i0 = static_cast<std::size_t>(y) * W + x;
      if (std::isfinite(disp.at(x, y)) || label[i0] != 0) continue;
      const int id = regions++;
      label[i0] = id;
      stack.assign(1, static_cast<int>(i0));
      int area = 0;
      bool border = false;
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        ++area;
        const int px = i % W, py = i / W;
        if (px == 0 || py == 0 || px == W - 1 || py == H - 1) border = true;
        const int nx[4] = {px - 1, px + 1, px, px};
        const int ny[4] = {py, py, py - 1, py + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || nx[k] >= W || ny[k] < 0 || ny[k] >= H) continue;
          const std::size_t j = static_cast<std::size_t>(ny[k]) * W + nx[k];
          if (!std::isfinite(disp.at(nx[k], ny[k])) && label[j] == 0) {
            label[j] = id;
            stack.push_back(static_cast<int>(j));
          }
        }
      }
      fillable.push_back(!border && area <= max_area ? 1 : 0);
    }
  int count = 0;
  for (int y = 0; y < H; ++y) {
    float* row = disp.row(y);
    int x = 0;
    while (x < W) {
      if (std::isfinite(row[x])) {
        ++x;
        continue;
      }
      int e = x;
      while (e < W && !std::isfinite(row[e])) ++e;
      const float l = x > 0 ? row[x - 1] : kInvalid;
      const float r = e < W ? row[e] : kInvalid;
      const float v = std::fmin(l, r);  // fmin: +inf on one side picks the other
      for (int k = x; k < e; ++k) {
        const int id = label[static_cast<std::size_t>(y) * W + k];
        if (std::isfinite(v) && fillable[static_cast<std::size_t>(id)]) {
          row[k] = v;
          ++count;
          if (filled) filled->at(k, y) = 1;
        }
      }
      x = e;
    }
  }
  return count;
}

}  // namespace sw::core
