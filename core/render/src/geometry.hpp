#pragma once
/// Triangles for the GPU: every shape of the scene's drawing (thick lines with round joins,
/// discs, rings, convex polygons, dashes) becomes coloured triangles in pixel coordinates
/// (x right, y down), so the renderer needs one trivial shader pair and one draw call.
#include <spacearm/render/drawing.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace spacearm::render::detail {

using Eigen::Vector2d;

struct Rgba {
  float r = 0, g = 0, b = 0, a = 1;
};
/// 0xRRGGBBAA to floats; `alpha` multiplies the colour's own alpha.
Rgba rgba(std::uint32_t c, float alpha = 1.0f);

class Mesh {
 public:
  /// Interleaved x, y, r, g, b, a per vertex.
  const std::vector<float>& data() const { return data_; }
  std::size_t vertices() const { return data_.size() / 6; }
  void clear() { data_.clear(); }
  /// Every shape of the drawing, in its order.
  void add(const Drawing& drawing);

  void triangle(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Rgba& col);
  void quad(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Vector2d& d, const Rgba& col);
  /// Filled disc of radius r (pixels).
  void disc(const Vector2d& c, double r, const Rgba& col);
  /// Annulus between r_in and r_out (pixels).
  void ring(const Vector2d& c, double r_in, double r_out, const Rgba& col);
  /// Filled convex polygon (vertices in order).
  void convex(const std::vector<Vector2d>& pts, const Rgba& col);
  /// A segment of the given width with square ends (no caps).
  void segment(const Vector2d& a, const Vector2d& b, double width, const Rgba& col);
  /// A polyline of the given width with round joins and round caps. Colours with alpha < 1
  /// overlap at the joins, so use opaque colours for translucent-looking lines.
  void polyline(const std::vector<Vector2d>& pts, double width, const Rgba& col, bool round = true);
  /// A dashed polyline: dash and gap lengths along the path (pixels).
  void dashed(const std::vector<Vector2d>& pts, double width, double dash, double gap, const Rgba& col);

 private:
  void vertex(const Vector2d& p, const Rgba& c);
  std::vector<float> data_;
};

/// Segments of a disc's outline for a radius in pixels (smooth at any size).
int circleSegments(double r_px);

}  // namespace spacearm::render::detail
