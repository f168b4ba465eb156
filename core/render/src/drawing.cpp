// The scene as shapes: satellite, arm, paths, obstacles, the reachable annulus, grid and
// scale bar, in pixels of an image of a view (drawing.hpp).
#include <spacearm/render/drawing.hpp>

#include <spacearm/dynamics.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace spacearm::render {

namespace {

/// The colour with its opacity multiplied by `alpha`.
std::uint32_t withAlpha(std::uint32_t c, double alpha) {
  const auto a = static_cast<std::uint32_t>(std::lround((c & 0xFF) * std::clamp(alpha, 0.0, 1.0)));
  return (c & 0xFFFFFF00u) | a;
}

/// The opaque mix of two colours: t = 0 gives a, 1 gives b.
std::uint32_t mix(std::uint32_t a, std::uint32_t b, double t) {
  std::uint32_t out = 0;
  for (int shift = 24; shift >= 8; shift -= 8) {
    const double ca = (a >> shift) & 0xFF, cb = (b >> shift) & 0xFF;
    const auto v = static_cast<std::uint32_t>(std::lround(ca + (cb - ca) * t));
    out |= std::min<std::uint32_t>(v, 255) << shift;
  }
  return out | 0xFF;
}


/// Side of the satellite's square body: the mount sits on a face, within sensible bounds.
double bodySide(const SystemParams& sys) {
  const Vector2d m = sys.satellite.mount;
  const double half = std::max(std::abs(m.x()), std::abs(m.y()));
  if (!(half > 0.05)) return 0.5;
  return std::clamp(2.0 * half, 0.2, 3.0);
}

double armLength(const SystemParams& sys) {
  double l = 0;
  for (const auto& link : sys.links) l += link.length;
  return l;
}

Vector2d rotate(const Vector2d& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

/// A round number near `x` (1, 2, 2.5 or 5 times a power of ten).
double niceStep(double x) {
  if (!(x > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  const double m = x / p;
  const double nice = m < 1.5 ? 1 : m < 2.25 ? 2 : m < 3.5 ? 2.5 : m < 7.5 ? 5 : 10;
  return nice * p;
}

std::string lengthLabel(double metres) {
  char buf[32];
  if (metres < 0.01)
    std::snprintf(buf, sizeof buf, "%g mm", metres * 1000);
  else if (metres < 1.0)
    std::snprintf(buf, sizeof buf, "%g cm", metres * 100);
  else
    std::snprintf(buf, sizeof buf, "%g m", metres);
  return buf;
}

/// Builds every shape of the scene in pixel coordinates.
class SceneBuilder {
 public:
  SceneBuilder(const View& view, int w, int h) : view_(view), w_(w), h_(h) {
    scale_ = w / view.width_m;
    u_ = std::max(1.0, std::min(w, h) / 500.0);
  }
  Vector2d px(const Vector2d& p) const { return worldToPixel(view_, w_, h_, p); }
  std::vector<Vector2d> px(const std::vector<Vector2d>& pts) const {
    std::vector<Vector2d> out;
    out.reserve(pts.size());
    for (const auto& p : pts) {
      if (!p.allFinite()) continue;
      out.push_back(px(p));
    }
    return out;
  }
  double u() const { return u_; }
  double metres(double m) const { return m * scale_; }

  void grid(Drawing& mesh) const {
    const double step = niceStep(90.0 / scale_);
    const Vector2d lo = pixelToWorld(view_, w_, h_, Vector2d(0, h_)), hi = pixelToWorld(view_, w_, h_, Vector2d(w_, 0));
    const auto line = kGridColour, axis = mix(kGridColour, 0xFFFFFFFF, 0.06);
    for (double x = std::ceil(lo.x() / step) * step; x <= hi.x(); x += step) {
      const bool zero = std::abs(x) < 1e-9 * step;
      const double xp = std::round(px(Vector2d(x, 0)).x()) + 0.5;
      mesh.segment({xp, 0}, {xp, double(h_)}, zero ? 1.6 : 1.0, zero ? axis : line);
    }
    for (double y = std::ceil(lo.y() / step) * step; y <= hi.y(); y += step) {
      const bool zero = std::abs(y) < 1e-9 * step;
      const double yp = std::round(px(Vector2d(0, y)).y()) + 0.5;
      mesh.segment({0, yp}, {double(w_), yp}, zero ? 1.6 : 1.0, zero ? axis : line);
    }
  }

  void reach(Drawing& mesh, const Reach& r) const {
    const Vector2d c = px(r.centre);
    mesh.ring(c, metres(r.r_min), metres(r.r_max), withAlpha(Palette::reach, 0.8));
    const auto edge = mix(Palette::reach, 0xFFFFFFFF, 0.12);
    const double lw = 1.0 * u_;
    if (r.r_min > 0) mesh.ring(c, metres(r.r_min) - 0.5 * lw, metres(r.r_min) + 0.5 * lw, edge);
    mesh.ring(c, metres(r.r_max) - 0.5 * lw, metres(r.r_max) + 0.5 * lw, edge);
    // The system's centre of mass, which the annulus is about.
    const double a = 5 * u_;
    mesh.segment(c - Vector2d(a, 0), c + Vector2d(a, 0), 1.2 * u_, edge);
    mesh.segment(c - Vector2d(0, a), c + Vector2d(0, a), 1.2 * u_, edge);
  }

  void obstacle(Drawing& mesh, const Obstacle& o) const {
    const Vector2d c = px(o.centre);
    const double r = std::max(metres(o.radius), 2.0);
    mesh.disc(c, r, Palette::obstacle);
    const double rim = std::min(1.6 * u_, 0.3 * r);
    mesh.ring(c, r - rim, r, mix(Palette::obstacle, 0xFFFFFFFF, 0.3));
  }

  void satellite(Drawing& mesh, const SystemParams& sys, const Kinematics& k) const {
    const double b = bodySide(sys), th = k.base_angle;
    const Vector2d o = k.base;
    auto P = [&](double x, double y) { return px(o + rotate(Vector2d(x, y), th)); };
    auto box = [&](double x0, double y0, double x1, double y1) {
      return std::vector<Vector2d>{P(x0, y0), P(x1, y0), P(x1, y1), P(x0, y1)};
    };
    // Solar panels on the faces at ±y of the body frame, each on a short boom.
    const double boom = 0.08 * b, plen = 0.95 * b, pw = 0.25 * b;
    const auto frame = mix(Palette::panel, 0xFFFFFFFF, 0.35);
    const auto cells = mix(Palette::panel, 0x000000FF, 0.35);
    const auto boomCol = mix(Palette::satellite, 0x000000FF, 0.3);
    for (int side : {-1, 1}) {
      const double y0 = side * 0.5 * b, y1 = side * (0.5 * b + boom), y2 = side * (0.5 * b + boom + plen);
      mesh.segment(P(0, y0), P(0, y1 + side * 0.5 * u_ / scale_), std::max(2.0 * u_, metres(0.05 * b)), boomCol);
      mesh.convex(box(-pw, y1, pw, y2), frame);
      const double inset = std::max(1.2 * u_ / scale_, 0.015 * b);
      const double yi1 = y1 + side * inset, yi2 = y2 - side * inset;
      mesh.convex(box(-pw + inset, yi1, pw - inset, yi2), Palette::panel);
      // Cell grid: 2 columns, a row every ~pw/2.
      const int rows = std::max(2, static_cast<int>(std::round(plen / (0.5 * pw))));
      const double lw = std::max(0.8, 0.8 * u_);
      if (metres(pw) > 12) {
        mesh.segment(P(0, yi1), P(0, yi2), lw, cells);
        for (int i = 1; i < rows; ++i) {
          const double y = yi1 + (yi2 - yi1) * i / rows;
          mesh.segment(P(-pw + inset, y), P(pw - inset, y), lw, cells);
        }
      }
    }
    // Body: an outline, the face, a darker inset and the centre-of-mass symbol.
    const double edge = std::max(1.5 * u_ / scale_, 0.02 * b);
    mesh.convex(box(-0.5 * b, -0.5 * b, 0.5 * b, 0.5 * b), mix(Palette::satellite, 0x000000FF, 0.45));
    mesh.convex(box(-0.5 * b + edge, -0.5 * b + edge, 0.5 * b - edge, 0.5 * b - edge), Palette::satellite);
    const double in = 0.16 * b;
    mesh.convex(box(-0.5 * b + in, -0.5 * b + in, 0.5 * b - in, 0.5 * b - in),
                mix(Palette::satellite, 0x000000FF, 0.12));
    // Mount flange where the first joint sits.
    const Vector2d m = sys.satellite.mount;
    if (m.norm() > 1e-6) {
      const Vector2d dir = m.normalized(), nrm(-dir.y(), dir.x());
      const double fl = 0.09 * b, fw = 0.06 * b;
      auto F = [&](double a, double c) { Vector2d v = m + dir * a + nrm * c; return P(v.x(), v.y()); };
      mesh.convex({F(-fw, -fl), F(0, -fl), F(0, fl), F(-fw, fl)}, mix(Palette::satellite, 0x000000FF, 0.35));
    }
    const double rc = std::max(3.0 * u_, metres(0.06 * b));
    const Vector2d c = px(o);
    mesh.disc(c, rc, 0x30343CFF);
    mesh.disc(c, rc - std::max(1.0, 0.2 * rc), 0xF4F5F7FF);
    // Two opposite dark quarters, turning with the body.
    for (int q : {0, 2}) {
      const double a0 = th + q * M_PI / 2;
      const int n = 8;
      for (int i = 0; i < n; ++i) {
        const double t0 = a0 + M_PI / 2 * i / n, t1 = a0 + M_PI / 2 * (i + 1) / n;
        const double rr = rc - std::max(1.0, 0.2 * rc);
        // pixel y is down: mirror the angle.
        mesh.triangle(c, c + rr * Vector2d(std::cos(t0), -std::sin(t0)), c + rr * Vector2d(std::cos(t1), -std::sin(t1)),
                      0x30343CFF);
      }
    }
  }

  double linkWidth(const SystemParams& sys) const {
    const double len = armLength(sys);
    // Physical width, but never so wide in a zoomed view that the arm hides the paths.
    const double cap = 0.035 * std::min(w_, h_);
    return std::max(3.0 * u_, std::min(cap, metres(std::clamp(0.04 * len, 0.01, 0.2))));
  }

  void arm(Drawing& mesh, const SystemParams& sys, const Kinematics& k) const {
    const int n = sys.joints();
    if (n == 0) return;
    const double w = linkWidth(sys), o = std::max(1.0, 0.12 * w);
    std::vector<Vector2d> pts;
    for (int i = 0; i < n; ++i) pts.push_back(px(k.joints[i]));
    pts.push_back(px(k.ee));
    const auto outline = mix(Palette::link, 0x000000FF, 0.5);
    for (int i = 0; i < n; ++i) {
      mesh.polyline({pts[i], pts[i + 1]}, w + 2 * o, outline);
    }
    for (int i = 0; i < n; ++i) mesh.polyline({pts[i], pts[i + 1]}, w, Palette::link);
    // Joints: white discs with a dark rim and hub.
    const double rj = 0.62 * w;
    for (int i = 0; i < n; ++i) {
      mesh.disc(pts[i], rj + o, 0x20242CFF);
      mesh.disc(pts[i], rj, Palette::joint);
      mesh.disc(pts[i], std::max(1.0, 0.3 * rj), 0x5A606CFF);
    }
    // End effector: a red disc and a ring around it.
    const double re = std::max(2.5 * u_, 0.55 * w);
    mesh.disc(pts[n], re + o, 0x20242CFF);
    mesh.disc(pts[n], re, Palette::end_effector);
    mesh.ring(pts[n], re + 2.2 * o + 1.5 * u_, re + 2.2 * o + 3.0 * u_, Palette::end_effector);
  }

  /// Scale bar at the bottom left, its length written above it.
  void scaleBar(Drawing& mesh) const {
    const double len = niceStep(0.18 * w_ / scale_);
    const double lp = len * scale_;
    const double m = 12 * u_;
    const Vector2d a(m, h_ - m), b(m + lp, h_ - m);
    const auto col = 0xC8CED8FF;
    const double lw = 2.0 * u_, tick = 5 * u_;
    mesh.segment(a, b, lw, col);
    mesh.segment(a + Vector2d(0, 0.5 * lw), a - Vector2d(0, tick), lw, col);
    mesh.segment(b + Vector2d(0, 0.5 * lw), b - Vector2d(0, tick), lw, col);
    mesh.label(Vector2d(a.x() + 0.5 * lp, a.y() - tick - 3 * u_), lengthLabel(len), col);
  }

 private:
  View view_;
  int w_, h_;
  double scale_, u_;
};

}  // namespace

Shape& Drawing::add(Shape::Kind kind, std::vector<Vector2d> points, std::uint32_t colour) {
  Shape& s = shapes.emplace_back();
  s.kind = kind;
  s.points = std::move(points);
  s.colour = colour;
  return s;
}

void Drawing::triangle(const Vector2d& a, const Vector2d& b, const Vector2d& c, std::uint32_t colour) {
  add(Shape::Kind::Triangle, {a, b, c}, colour);
}

void Drawing::convex(std::vector<Vector2d> pts, std::uint32_t colour) {
  if (pts.size() >= 3) add(Shape::Kind::Convex, std::move(pts), colour);
}

void Drawing::segment(const Vector2d& a, const Vector2d& b, double width, std::uint32_t colour) {
  add(Shape::Kind::Segment, {a, b}, colour).width = width;
}

void Drawing::polyline(std::vector<Vector2d> pts, double width, std::uint32_t colour, bool round) {
  if (pts.empty()) return;
  Shape& s = add(Shape::Kind::Polyline, std::move(pts), colour);
  s.width = width;
  s.round = round;
}

void Drawing::dashed(std::vector<Vector2d> pts, double width, double dash, double gap, std::uint32_t colour) {
  if (pts.size() < 2) return;
  Shape& s = add(Shape::Kind::Dashed, std::move(pts), colour);
  s.width = width;
  s.dash = dash;
  s.gap = gap;
}

void Drawing::disc(const Vector2d& c, double r, std::uint32_t colour) { add(Shape::Kind::Disc, {c}, colour).radius = r; }

void Drawing::ring(const Vector2d& c, double r_in, double r_out, std::uint32_t colour) {
  Shape& s = add(Shape::Kind::Ring, {c}, colour);
  s.inner = r_in;
  s.radius = r_out;
}

std::vector<Vector2d> satelliteOutline(const SystemParams& sys) {
  const double b = bodySide(sys);
  const double reach_y = 0.5 * b + 0.08 * b + 0.95 * b, hw = 0.25 * b;
  return {{-0.5 * b, -reach_y}, {0.5 * b, -reach_y}, {0.5 * b, reach_y}, {-0.5 * b, reach_y},
          {-hw, -reach_y}, {hw, reach_y}};
}

Drawing sceneDrawing(const SceneContent& content, const View& view, int w, int h, const SceneLayers& layers) {
  const SystemParams& sys = content.system;
  if (content.q.size() != sys.dofs())
    throw std::invalid_argument("render: q has the wrong size: expected " + std::to_string(sys.dofs()) + ", got " +
                                std::to_string(content.q.size()));
  if (!(view.width_m > 0) || !std::isfinite(view.width_m) || !view.centre.allFinite())
    throw std::invalid_argument("render: the view needs a positive width and a finite centre");
  SceneBuilder sb(view, w, h);
  const double u = sb.u();
  Drawing d;
  if (layers.grid) sb.grid(d);
  if (content.reach) sb.reach(d, *content.reach);
  for (const auto& o : content.obstacles) sb.obstacle(d, o);
  if (content.reference.size() >= 2) d.dashed(sb.px(content.reference), 1.7 * u, 9 * u, 6 * u, Palette::reference);
  if (content.trace_overlay.size() >= 2) d.polyline(sb.px(content.trace_overlay), 2.2 * u, Palette::trace_overlay);
  if (content.trace.size() >= 2) d.polyline(sb.px(content.trace), 2.2 * u, Palette::trace);
  if (!content.predicted.empty()) {
    const auto pts = sb.px(content.predicted);
    d.polyline(pts, 1.6 * u, Palette::predicted);
    for (const auto& p : pts) d.disc(p, 2.2 * u, Palette::predicted);
  }
  const Kinematics k = kinematics(sys, content.q);
  sb.satellite(d, sys, k);
  sb.arm(d, sys, k);
  if (layers.scale_bar) sb.scaleBar(d);
  return d;
}

Drawing systemDrawing(const SystemParams& system, const VectorXd& q, const View& view, int w, int h) {
  SceneContent content;
  content.system = system;
  content.q = q;
  return sceneDrawing(content, view, w, h, SceneLayers{false, false});
}

View fitView(const SceneContent& content, int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0) throw InputError("fitView: the image size must be positive");
  const SystemParams& sys = content.system;
  Vector2d lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  Vector2d hi = -lo;
  auto add = [&](const Vector2d& p) {
    if (!p.allFinite()) return;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  auto addCircle = [&](const Vector2d& c, double r) {
    add(c - Vector2d(r, r));
    add(c + Vector2d(r, r));
  };
  if (content.q.size() == sys.dofs()) {
    const Kinematics k = kinematics(sys, content.q);
    for (const auto& c : satelliteOutline(sys)) add(k.base + rotate(c, k.base_angle));
    for (const auto& j : k.joints) add(j);
    add(k.ee);
    if (!content.reach && !k.joints.empty()) addCircle(k.joints.front(), armLength(sys));
  }
  if (content.reach) addCircle(content.reach->centre, content.reach->r_max);
  for (const auto* path : {&content.trace, &content.reference, &content.predicted, &content.trace_overlay})
    for (const auto& p : *path) add(p);
  for (const auto& o : content.obstacles) addCircle(o.centre, o.radius);
  View v;
  if (!(hi.x() >= lo.x())) return v;
  const double aspect = static_cast<double>(width_px) / height_px;
  const Vector2d size = hi - lo;
  const double width = std::max({size.x(), size.y() * aspect, 0.2}) * 1.12;
  v.centre = 0.5 * (lo + hi);
  v.width_m = width;
  return v;
}

}  // namespace spacearm::render
