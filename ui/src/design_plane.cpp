#include <algorithm>
#include <cmath>
#include <spacearm/spatial_simulation.hpp>
#include <spacearm/ui/design_plane.hpp>

namespace spacearm::ui {

namespace {

constexpr double kRad = M_PI / 180.0;

Vector3d initialEndEffector(const Scenario& s) { return kinematics(*s.spatial, s.initial.q).ee; }

/// The direction of world vector d in the plane [deg].
double headingIn(const DesignPlane& plane, const Vector3d& d) {
  return std::atan2(d.dot(plane.e2), d.dot(plane.e1)) / kRad;
}
/// Whether b turns counter-clockwise from a, seen in the plane (from the side e₁ × e₂ points to).
bool counterClockwise(const DesignPlane& plane, const Vector3d& a, const Vector3d& b) {
  return a.cross(b).dot(plane.e1.cross(plane.e2)) > 0;
}
/// The unit world vector at `deg` from e₁ towards e₂.
Vector3d along(const DesignPlane& plane, double deg) {
  return std::cos(deg * kRad) * plane.e1 + std::sin(deg * kRad) * plane.e2;
}

}  // namespace

bool designsInPlane(const Scenario& s) {
  const std::string& t = s.reference.type;
  return s.spatial && (t == "square" || t == "circle" || t == "polyline");
}

DesignPlane designPlaneOf(const Scenario& s) {
  if (!designsInPlane(s))
    throw InputError("reference.type: the designer draws a spatial square, circle or polyline in its plane, not \"" +
                     s.reference.type + "\"");
  const Vector3d ee0 = initialEndEffector(s);
  const auto ref = makeSpatialReference(s);
  DesignPlane plane;
  plane.e1 = ref->axis(0);
  plane.e2 = ref->axis(1);
  const Vector3d normal = plane.e1.cross(plane.e2);
  plane.origin = ee0 - (ee0 - ref->origin()).dot(normal) * normal;
  return plane;
}

Scenario planarStandIn(const Scenario& s, const DesignPlane& plane) {
  const auto ref = makeSpatialReference(s);
  Scenario p = s;
  p.spatial.reset();
  p.spatial_plant.reset();
  p.plant.reset();
  p.system = paperScenario().system;
  p.initial.q.resize(0);  // no arm to draw, no reach to compute
  p.initial.v.resize(0);
  ReferenceSpec& R = p.reference;
  R.planner.obstacles.clear();
  R.start = plane.inPlane(ref->at(0).p);
  if (R.type == "square") {
    R.heading_deg = headingIn(plane, ref->axis(0));
    R.ccw = counterClockwise(plane, ref->axis(0), ref->axis(1));
  } else if (R.type == "circle") {
    // It starts at centre + r·e₁ of its own axes: its centre lies along −e₁ from the start.
    R.centre_deg = headingIn(plane, -ref->axis(0));
    R.ccw = counterClockwise(plane, ref->axis(0), ref->axis(1));
  } else if (R.type == "polyline") {
    R.waypoints.clear();
    for (const Vector3d& w : s.reference.spatial_waypoints) R.waypoints.push_back(plane.inPlane(w));
  }
  return p;
}

Scenario fromPlanarStandIn(const Scenario& s, const Scenario& stand_in, const DesignPlane& plane) {
  Scenario out = s;
  ReferenceSpec& R = out.reference;
  const ReferenceSpec& P = stand_in.reference;
  R.type = P.type;
  R.side = P.side;
  R.side_duration = P.side_duration;
  R.radius = P.radius;
  R.period = P.period;
  R.speed = P.speed;
  R.segment_durations = P.segment_durations;
  R.time_law = P.time_law;
  R.hold = P.hold;
  const Vector2d start = P.start ? *P.start : plane.inPlane(initialEndEffector(s));
  if (P.type == "square") {
    // The planar square's first side along its heading, the second a quarter turn on.
    const Vector3d e1 = along(plane, P.heading_deg), e2 = along(plane, P.heading_deg + (P.ccw ? 90.0 : -90.0));
    R.first_axis = e1;
    R.second_axis = e2;
    R.centre = plane.world(start) + 0.5 * P.side * (e1 + e2);
  } else if (P.type == "circle") {
    const Vector3d to_centre = along(plane, P.centre_deg);
    R.first_axis = -to_centre;
    R.second_axis = along(plane, P.centre_deg + (P.ccw ? -90.0 : 90.0));
    R.centre = plane.world(start) + P.radius * to_centre;
  } else if (P.type == "polyline") {
    R.spatial_waypoints.clear();
    const Vector3d first = plane.world(start), ee0 = initialEndEffector(s);
    if ((first - ee0).norm() > 1e-9) {
      // The spatial polyline starts at the initial end effector: the stand-in's start is a
      // waypoint of its own, reached at the polyline's speed.
      R.spatial_waypoints.push_back(first);
      if (!R.segment_durations.empty())
        R.segment_durations.insert(R.segment_durations.begin(), std::max(0.1, (first - ee0).norm() / R.speed));
    }
    // A waypoint the edit left where it was keeps its place off the plane; one added or
    // moved goes on the plane.
    for (const Vector2d& w : P.waypoints) {
      const auto kept = std::find_if(s.reference.spatial_waypoints.begin(), s.reference.spatial_waypoints.end(),
                                     [&](const Vector3d& old) { return (plane.inPlane(old) - w).norm() < 1e-12; });
      R.spatial_waypoints.push_back(kept != s.reference.spatial_waypoints.end() ? *kept : plane.world(w));
    }
  }
  return out;
}

}  // namespace spacearm::ui
