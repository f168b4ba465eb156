#include "inset.hpp"

#include <algorithm>

namespace spacearm::render::detail {

std::optional<View> insetView(const SceneContent& content, const View& main, int main_w, int inset_w, int inset_h) {
  if (content.reference.size() < 2) return std::nullopt;
  Vector2d lo = content.reference.front(), hi = lo;
  for (const auto& p : content.reference) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double aspect = static_cast<double>(inset_w) / inset_h;
  const Vector2d size = hi - lo;
  const double width = std::max({size.x() * 1.35, size.y() * 1.35 * aspect, 0.03});
  // Not worth it if the path is already large in the main view.
  if (width / main.width_m * main_w > 0.6 * inset_w * 1.5) return std::nullopt;
  View v;
  v.centre = 0.5 * (lo + hi);
  v.width_m = width;
  return v;
}

void pasteInset(Image& image, const Image& inset) {
  const int m = std::max(6, image.width / 80), frame = std::max(1, image.width / 400);
  const int x0 = image.width - m - inset.width, y0 = image.height - m - inset.height;
  if (x0 < frame || y0 < frame) return;
  for (int y = -frame; y < inset.height + frame; ++y)
    for (int x = -frame; x < inset.width + frame; ++x) {
      std::uint8_t* d = &image.rgba[(static_cast<std::size_t>(y0 + y) * image.width + (x0 + x)) * 4];
      if (x < 0 || y < 0 || x >= inset.width || y >= inset.height) {
        d[0] = 0x8A, d[1] = 0x93, d[2] = 0xA3, d[3] = 255;
      } else {
        const std::uint8_t* s = &inset.rgba[(static_cast<std::size_t>(y) * inset.width + x) * 4];
        std::copy_n(s, 4, d);
      }
    }
}

}  // namespace spacearm::render::detail
