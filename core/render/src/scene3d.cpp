// The 3-D scene of a spatial system: its triangles, the orbit camera and the scene of a run.
#include <spacearm/render/scene.hpp>
#include <spacearm/render/scene3d.hpp>

#include <spacearm/scenario.hpp>
#include <spacearm/spatial_simulation.hpp>

#include "geometry3d.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace spacearm::render {

namespace detail {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

namespace {
constexpr double kPi = 3.14159265358979323846;

/// Two unit vectors completing the unit vector a to a right-handed frame.
void perpendiculars(const Vector3d& a, Vector3d& e1, Vector3d& e2) {
  const Vector3d helper = std::abs(a.x()) < 0.9 ? Vector3d::UnitX() : Vector3d::UnitY();
  e1 = a.cross(helper).normalized();
  e2 = a.cross(e1);
}

/// The satellite's box: the sides of a homogeneous box with the satellite's mass and
/// principal moments (a_i² = 6 (I_j + I_k − I_i) / m), along its principal axes.
struct SatelliteBox {
  Matrix3d axes;   ///< columns: principal axes, satellite frame
  Vector3d half;   ///< half sides along them
};
SatelliteBox satelliteBox(const SpatialSatellite& sat) {
  const Eigen::SelfAdjointEigenSolver<Matrix3d> es(inertiaTensor(sat.inertia));
  const Vector3d I = es.eigenvalues();
  SatelliteBox box;
  box.axes = es.eigenvectors();
  if (box.axes.determinant() < 0) box.axes.col(2) = -box.axes.col(2);
  for (int i = 0; i < 3; ++i) {
    const double side_sq = 6.0 * (I[(i + 1) % 3] + I[(i + 2) % 3] - I[i]) / sat.mass;
    box.half[i] = 0.5 * std::sqrt(std::max(side_sq, 1e-4));
  }
  return box;
}

/// The panels: one on each side of the box along its second axis, with a boom.
struct Panel {
  Vector3d centre, boom_start, boom_end, half;
};
std::vector<Panel> panelsOf(const SatelliteBox& box) {
  const double length = 2.4 * box.half.maxCoeff(), gap = 0.25 * length;
  std::vector<Panel> panels;
  for (double side : {1.0, -1.0}) {
    Panel p;
    const double inner = box.half[1] + gap;
    p.centre = Vector3d(0, side * (inner + 0.5 * length), 0);
    p.boom_start = Vector3d(0, side * box.half[1], 0);
    p.boom_end = Vector3d(0, side * inner, 0);
    p.half = Vector3d(0.015 * length, 0.5 * length, 0.9 * box.half[2]);
    panels.push_back(p);
  }
  return panels;
}

double armReach(const SpatialSystem& sys) {
  double reach = sys.ee.norm();
  for (std::size_t b = 1; b < sys.links.size(); ++b) reach += sys.links[b].joint_origin.norm();
  return reach;
}

/// Every point the scene spans, for framing it.
std::vector<Vector3d> scenePoints(const SpatialSceneContent& c) {
  const SpatialKinematics k = kinematics(c.system, c.q);
  const SatelliteBox box = satelliteBox(c.system.satellite);
  const Matrix3d R = k.base_rotation * box.axes;
  std::vector<Vector3d> pts{k.base, k.ee};
  for (int corner = 0; corner < 8; ++corner) {
    const Vector3d s((corner & 1) ? 1 : -1, (corner & 2) ? 1 : -1, (corner & 4) ? 1 : -1);
    pts.push_back(k.base + R * s.cwiseProduct(box.half));
  }
  for (const Panel& p : panelsOf(box))
    for (double e : {-1.0, 1.0}) pts.push_back(k.base + R * (p.centre + e * Vector3d(0, p.half.y(), p.half.z())));
  pts.insert(pts.end(), k.joints.begin(), k.joints.end());
  pts.insert(pts.end(), c.trace.begin(), c.trace.end());
  pts.insert(pts.end(), c.trace_overlay.begin(), c.trace_overlay.end());
  pts.insert(pts.end(), c.reference.begin(), c.reference.end());
  pts.insert(pts.end(), c.predicted.begin(), c.predicted.end());
  for (const SphereObstacle& o : c.obstacles)
    for (int k = 0; k < 6; ++k) pts.push_back(o.centre + (k % 2 ? 1.0 : -1.0) * o.radius * Vector3d::Unit(k / 2));
  return pts;
}

void checkConfiguration(const SpatialSceneContent& c) {
  if (c.q.size() != c.system.configurations())
    throw std::invalid_argument("spatial scene: the configuration has " + std::to_string(c.q.size()) +
                                " entries, the system needs " + std::to_string(c.system.configurations()));
}

}  // namespace

void Mesh3d::vertex(const Vector3d& p, const Vector3d& n, std::uint32_t colour) {
  const float rgba[4] = {((colour >> 24) & 0xFF) / 255.0f, ((colour >> 16) & 0xFF) / 255.0f,
                         ((colour >> 8) & 0xFF) / 255.0f, (colour & 0xFF) / 255.0f};
  data_.insert(data_.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                             static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()), rgba[0],
                             rgba[1], rgba[2], rgba[3]});
}

void Mesh3d::quad(const Corner& a, const Corner& b, const Corner& c, const Corner& d, std::uint32_t colour) {
  for (const Corner* k : {&a, &b, &c, &a, &c, &d}) vertex(k->position, k->normal, colour);
}

void Mesh3d::triangle(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& normal,
                      std::uint32_t colour) {
  vertex(a, normal, colour);
  vertex(b, normal, colour);
  vertex(c, normal, colour);
}

void Mesh3d::box(const Vector3d& c, const Matrix3d& R, const Vector3d& half, std::uint32_t colour) {
  for (int axis = 0; axis < 3; ++axis) {
    const int i = (axis + 1) % 3, j = (axis + 2) % 3;
    for (double side : {1.0, -1.0}) {
      const Vector3d n = side * R.col(axis), centre = c + half[axis] * n;
      const Vector3d u = half[i] * R.col(i), w = side * half[j] * R.col(j);
      triangle(centre - u - w, centre + u - w, centre + u + w, n, colour);
      triangle(centre - u - w, centre + u + w, centre - u + w, n, colour);
    }
  }
}

void Mesh3d::cylinder(const Vector3d& a, const Vector3d& b, double radius, std::uint32_t colour, int sides) {
  const Vector3d d = b - a;
  const double length = d.norm();
  if (length < 1e-12) return;
  Vector3d e1, e2;
  perpendiculars(d / length, e1, e2);
  for (int k = 0; k < sides; ++k) {
    const double t0 = 2 * kPi * k / sides, t1 = 2 * kPi * (k + 1) / sides;
    const Vector3d n0 = std::cos(t0) * e1 + std::sin(t0) * e2, n1 = std::cos(t1) * e1 + std::sin(t1) * e2;
    quad({a + radius * n0, n0}, {a + radius * n1, n1}, {b + radius * n1, n1}, {b + radius * n0, n0}, colour);
    triangle(a, a + radius * n1, a + radius * n0, -d / length, colour);
    triangle(b, b + radius * n0, b + radius * n1, d / length, colour);
  }
}

void Mesh3d::sphere(const Vector3d& c, double radius, std::uint32_t colour, int slices, int stacks) {
  auto point = [&](int i, int j) {
    const double theta = kPi * j / stacks, phi = 2 * kPi * i / slices;
    return Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
  };
  for (int j = 0; j < stacks; ++j) {
    for (int i = 0; i < slices; ++i) {
      const Vector3d p00 = point(i, j), p10 = point(i + 1, j), p01 = point(i, j + 1), p11 = point(i + 1, j + 1);
      quad({c + radius * p00, p00}, {c + radius * p01, p01}, {c + radius * p11, p11}, {c + radius * p10, p10}, colour);
    }
  }
}

void Mesh3d::tube(const std::vector<Vector3d>& points, double radius, std::uint32_t colour) {
  for (std::size_t i = 1; i < points.size(); ++i) {
    cylinder(points[i - 1], points[i], radius, colour, 10);
    if (i + 1 < points.size()) {
      const Vector3d a = points[i] - points[i - 1], b = points[i + 1] - points[i];
      // A sphere only where the tube turns visibly (the square's corners, not every sample).
      if (a.norm() > 1e-12 && b.norm() > 1e-12 && a.normalized().dot(b.normalized()) < 0.94)
        sphere(points[i], radius, colour, 10, 6);
    }
  }
}

void Mesh3d::dashedTube(const std::vector<Vector3d>& points, double radius, double dash, double gap,
                        std::uint32_t colour) {
  std::vector<Vector3d> piece;
  double phase = 0;  // distance travelled in the current dash (< dash) or gap (≥ dash)
  for (std::size_t i = 1; i < points.size(); ++i) {
    Vector3d a = points[i - 1];
    double left = (points[i] - a).norm();
    const Vector3d dir = left > 0 ? Vector3d((points[i] - a) / left) : Vector3d::Zero();
    while (left > 0) {
      const bool in_dash = phase < dash;
      const double step = std::min(left, in_dash ? dash - phase : dash + gap - phase);
      const Vector3d b = a + step * dir;
      if (in_dash) {
        if (piece.empty()) piece.push_back(a);
        piece.push_back(b);
      }
      phase += step;
      left -= step;
      a = b;
      if (phase >= dash && !piece.empty()) {
        tube(piece, radius, colour);
        piece.clear();
      }
      if (phase >= dash + gap) phase = 0;
    }
  }
  if (piece.size() >= 2) tube(piece, radius, colour);
}

double linkRadius(const SpatialSceneContent& content) {
  return content.link_radius_m > 0 ? content.link_radius_m : std::max(0.01, 0.025 * armReach(content.system));
}

Mesh3d spatialSceneMesh(const SpatialSceneContent& c) {
  checkConfiguration(c);
  const SpatialKinematics k = kinematics(c.system, c.q);
  const SatelliteBox box = satelliteBox(c.system.satellite);
  const Matrix3d R = k.base_rotation * box.axes;
  const double r = linkRadius(c);
  Mesh3d mesh;
  if (c.satellite) {
    mesh.box(k.base, R, box.half, Palette::satellite);
    for (const Panel& p : panelsOf(box)) {
      mesh.box(k.base + R * p.centre, R, p.half, Palette::panel);
      mesh.cylinder(k.base + R * p.boom_start, k.base + R * p.boom_end, 0.6 * r, Palette::satellite, 12);
    }
  }
  const int n = c.system.joints();
  // The pedestal from the satellite's centre to joint 1 (inside the box when it sits on a face).
  if (n > 0 && c.satellite) mesh.cylinder(k.base, k.joints[0], r, Palette::link);
  for (int b = 0; b < n; ++b) {
    const Vector3d end = b + 1 < n ? k.joints[b + 1] : k.ee;
    mesh.cylinder(k.joints[b], end, r, Palette::link);
    mesh.cylinder(k.joints[b] - 1.6 * r * k.axes[b], k.joints[b] + 1.6 * r * k.axes[b], 1.45 * r, Palette::joint);
  }
  mesh.sphere(k.ee, 1.3 * r, Palette::end_effector);
  for (const SphereObstacle& o : c.obstacles) mesh.sphere(o.centre, o.radius, Palette::obstacle, 32, 16);
  // The reference widest and dashed, the run within it, the compared run within that: each
  // shows where it parts from the others, and the run and the reference everywhere.
  mesh.dashedTube(c.reference, 0.45 * r, 3 * r, 3 * r, Palette::reference);
  mesh.tube(c.trace, 0.35 * r, Palette::trace);
  mesh.tube(c.trace_overlay, 0.22 * r, Palette::trace_overlay);
  mesh.tube(c.predicted, 0.3 * r, Palette::predicted);
  return mesh;
}

Vector3d eyePosition(const OrbitView& v) {
  const double az = v.azimuth_deg * kDeg, el = v.elevation_deg * kDeg;
  return v.target + v.distance_m * Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

Eigen::Matrix4d viewProjection(const OrbitView& v, int width_px, int height_px) {
  const Vector3d eye = eyePosition(v);
  const Vector3d f = (v.target - eye).normalized();
  const Vector3d s = f.cross(Vector3d::UnitZ()).normalized(), u = s.cross(f);
  Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
  view.block<1, 3>(0, 0) = s.transpose();
  view.block<1, 3>(1, 0) = u.transpose();
  view.block<1, 3>(2, 0) = -f.transpose();
  view(0, 3) = -s.dot(eye);
  view(1, 3) = -u.dot(eye);
  view(2, 3) = f.dot(eye);
  const double near = 0.02 * v.distance_m, far = 20.0 * v.distance_m;
  const double t = 1.0 / std::tan(0.5 * v.field_of_view_deg * kDeg), aspect = double(width_px) / height_px;
  Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
  proj(0, 0) = t / aspect;
  proj(1, 1) = t;
  proj(2, 2) = -(far + near) / (far - near);
  proj(2, 3) = -2.0 * far * near / (far - near);
  proj(3, 2) = -1.0;
  return proj * view;
}

}  // namespace detail

bool projectToPixel(const OrbitView& view, int width_px, int height_px, const Vector3d& p, Eigen::Vector2d& px) {
  const Eigen::Vector4d clip = detail::viewProjection(view, width_px, height_px) * p.homogeneous();
  if (clip.w() <= 1e-12) return false;
  px = Eigen::Vector2d((clip.x() / clip.w() + 1.0) * 0.5 * width_px, (1.0 - clip.y() / clip.w()) * 0.5 * height_px);
  return true;
}

OrbitView parseOrbitView(const std::string& text) {
  auto bad = [&](const std::string& why) {
    return InputError("--view \"" + text + "\": " + why + " (expected az,el or az,el,dist: degrees, degrees, metres)");
  };
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end || !std::isfinite(x)) throw bad("\"" + item + "\" is not a number");
    values.push_back(x);
    start = comma + 1;
  }
  if (values.size() < 2 || values.size() > 3) throw bad("two or three numbers");
  OrbitView v;
  v.azimuth_deg = values[0];
  v.elevation_deg = values[1];
  if (std::abs(v.elevation_deg) > 89) throw bad("the elevation must be within ±89°");
  if (values.size() == 3) {
    if (values[2] <= 0) throw bad("the distance must be positive");
    v.distance_m = values[2];
  } else {
    v.distance_m = 0;  // fitOrbitView picks it
  }
  return v;
}

OrbitView fitOrbitView(const SpatialSceneContent& content, OrbitView view, int width_px, int height_px,
                       bool keep_distance) {
  detail::checkConfiguration(content);
  return detail::fitToPoints(detail::scenePoints(content), view, width_px, height_px, keep_distance);
}

std::optional<OrbitView> detail::insetOrbitView(const SpatialSceneContent& content, const OrbitView& main, int main_w,
                                                int main_h, int inset_w, int inset_h) {
  if (content.reference.size() < 2) return std::nullopt;
  std::vector<Vector3d> pts = content.reference;
  // Not worth it if the path already spans a good part of the main view.
  Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300), px;
  for (const Vector3d& p : pts) {
    if (!projectToPixel(main, main_w, main_h, p, px)) continue;
    lo = lo.cwiseMin(px);
    hi = hi.cwiseMax(px);
  }
  if ((hi - lo).maxCoeff() > 0.25 * main_w) return std::nullopt;
  pts.insert(pts.end(), content.trace.begin(), content.trace.end());
  pts.push_back(kinematics(content.system, content.q).ee);
  return fitToPoints(pts, main, inset_w, inset_h, false);
}

OrbitView detail::fitToPoints(const std::vector<Vector3d>& pts, OrbitView view, int width_px, int height_px,
                              bool keep_distance) {
  Vector3d lo = pts[0], hi = pts[0];
  for (const Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  view.target = 0.5 * (lo + hi);
  if (keep_distance && view.distance_m > 0) return view;
  // Back from the bounding sphere's distance, then in while every point stays inside the
  // image with a margin.
  double radius = 0;
  for (const Vector3d& p : pts) radius = std::max(radius, (p - view.target).norm());
  const double half_fov = 0.5 * view.field_of_view_deg * kDeg;
  const double half_fov_x = std::atan(std::tan(half_fov) * width_px / height_px);
  view.distance_m = std::max(radius, 0.01) / std::sin(std::min(half_fov, half_fov_x));
  auto fits = [&](const OrbitView& v) {
    for (const Vector3d& p : pts) {
      Eigen::Vector2d px;
      if (!projectToPixel(v, width_px, height_px, p, px)) return false;
      if (px.x() < 0.06 * width_px || px.x() > 0.94 * width_px || px.y() < 0.1 * height_px || px.y() > 0.94 * height_px)
        return false;
    }
    return true;
  };
  for (int i = 0; i < 30; ++i) {
    OrbitView closer = view;
    closer.distance_m *= 0.95;
    if (!fits(closer)) break;
    view = closer;
  }
  return view;
}

SpatialSceneContent spatialSceneAt(const SpatialSimulation& sim, double t) {
  const Scenario& sc = sim.scenario();
  SpatialSceneContent c;
  c.system = sc.spatialPlant();  // the real arm
  c.reference = sim.reference().path();
  c.obstacles = sc.reference.planner.spatial_obstacles;
  const auto& samples = sim.samples();
  if (t < 0 || samples.empty()) {
    c.q = samples.empty() ? (t < 0 ? sc.initial.q : sim.state().q) : samples.front().x.q;
    return c;
  }
  std::size_t last = 0;
  while (last + 1 < samples.size() && samples[last + 1].t <= t + 1e-9) ++last;
  for (std::size_t i = 0; i <= last; ++i) c.trace.push_back(samples[i].ee);
  if (sim.finished() && t >= sim.time() - 1e-9) {
    c.q = sim.state().q;
    c.trace.push_back(kinematics(c.system, c.q).ee);
  } else {
    c.q = samples[last].x.q;
    c.predicted = samples[last].predicted_ee;
  }
  return c;
}

}  // namespace spacearm::render
