#include "geometry.hpp"

#include <algorithm>
#include <cmath>

namespace spacearm::render::detail {

Rgba rgba(std::uint32_t c, float alpha) {
  return {((c >> 24) & 0xFF) / 255.0f, ((c >> 16) & 0xFF) / 255.0f, ((c >> 8) & 0xFF) / 255.0f,
          (c & 0xFF) / 255.0f * alpha};
}

int circleSegments(double r_px) {
  return std::clamp(static_cast<int>(std::ceil(2.0 * M_PI * r_px / 3.0)), 12, 256);
}

void Mesh::add(const Drawing& drawing) {
  for (const Shape& s : drawing.shapes) {
    const Rgba c = rgba(s.colour);
    switch (s.kind) {
      case Shape::Kind::Triangle: triangle(s.points[0], s.points[1], s.points[2], c); break;
      case Shape::Kind::Convex: convex(s.points, c); break;
      case Shape::Kind::Segment: segment(s.points[0], s.points[1], s.width, c); break;
      case Shape::Kind::Polyline: polyline(s.points, s.width, c, s.round); break;
      case Shape::Kind::Dashed: dashed(s.points, s.width, s.dash, s.gap, c); break;
      case Shape::Kind::Disc: disc(s.points[0], s.radius, c); break;
      case Shape::Kind::Ring: ring(s.points[0], s.inner, s.radius, c); break;
    }
  }
}

void Mesh::vertex(const Vector2d& p, const Rgba& c) {
  data_.insert(data_.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()), c.r, c.g, c.b, c.a});
}

void Mesh::triangle(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Rgba& col) {
  vertex(a, col);
  vertex(b, col);
  vertex(c, col);
}

void Mesh::quad(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Vector2d& d, const Rgba& col) {
  triangle(a, b, c, col);
  triangle(a, c, d, col);
}

void Mesh::disc(const Vector2d& c, double r, const Rgba& col) {
  if (!(r > 0)) return;
  const int n = circleSegments(r);
  Vector2d prev = c + Vector2d(r, 0);
  for (int i = 1; i <= n; ++i) {
    const double a = 2.0 * M_PI * i / n;
    Vector2d p = c + r * Vector2d(std::cos(a), std::sin(a));
    triangle(c, prev, p, col);
    prev = p;
  }
}

void Mesh::ring(const Vector2d& c, double r_in, double r_out, const Rgba& col) {
  if (!(r_out > r_in) || r_in < 0) return;
  const int n = circleSegments(r_out);
  for (int i = 0; i < n; ++i) {
    const double a0 = 2.0 * M_PI * i / n, a1 = 2.0 * M_PI * (i + 1) / n;
    Vector2d u0(std::cos(a0), std::sin(a0)), u1(std::cos(a1), std::sin(a1));
    quad(c + r_in * u0, c + r_out * u0, c + r_out * u1, c + r_in * u1, col);
  }
}

void Mesh::convex(const std::vector<Vector2d>& pts, const Rgba& col) {
  for (std::size_t i = 2; i < pts.size(); ++i) triangle(pts[0], pts[i - 1], pts[i], col);
}

void Mesh::segment(const Vector2d& a, const Vector2d& b, double width, const Rgba& col) {
  Vector2d d = b - a;
  const double len = d.norm();
  if (!(len > 1e-9)) return;
  Vector2d n = Vector2d(-d.y(), d.x()) / len * (0.5 * width);
  quad(a + n, b + n, b - n, a - n, col);
}

void Mesh::polyline(const std::vector<Vector2d>& pts, double width, const Rgba& col, bool round) {
  if (pts.empty()) return;
  for (std::size_t i = 1; i < pts.size(); ++i) segment(pts[i - 1], pts[i], width, col);
  if (!round) return;
  // Round joins and caps; small discs are cheap and hide the gaps at the corners.
  const double r = 0.5 * width;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (i > 0 && i + 1 < pts.size()) {
      // Skip the join where the path goes straight on (dense samples of a smooth curve).
      Vector2d d0 = pts[i] - pts[i - 1], d1 = pts[i + 1] - pts[i];
      const double n0 = d0.norm(), n1 = d1.norm();
      if (n0 > 1e-9 && n1 > 1e-9 && d0.dot(d1) / (n0 * n1) > 0.9995) continue;
    }
    disc(pts[i], r, col);
  }
}

void Mesh::dashed(const std::vector<Vector2d>& pts, double width, double dash, double gap, const Rgba& col) {
  if (pts.size() < 2 || !(dash > 0) || !(gap >= 0)) return;
  const double period = dash + gap;
  double phase = 0;  // distance into the current period
  std::vector<Vector2d> piece;
  auto flush = [&]() {
    if (piece.size() >= 2) polyline(piece, width, col, false);
    piece.clear();
  };
  for (std::size_t i = 1; i < pts.size(); ++i) {
    Vector2d a = pts[i - 1], b = pts[i];
    double len = (b - a).norm(), done = 0;
    if (!(len > 1e-9)) continue;
    Vector2d u = (b - a) / len;
    while (done < len - 1e-12) {
      const bool on = phase < dash;
      const double left = on ? dash - phase : period - phase;
      const double stepLen = std::min(left, len - done);
      Vector2d p0 = a + u * done, p1 = a + u * (done + stepLen);
      if (on) {
        if (piece.empty()) piece.push_back(p0);
        piece.push_back(p1);
      }
      done += stepLen;
      phase += stepLen;
      if (phase >= period - 1e-12) phase = 0;
      if (on && phase >= dash - 1e-12) flush();
    }
  }
  flush();
}

}  // namespace spacearm::render::detail
