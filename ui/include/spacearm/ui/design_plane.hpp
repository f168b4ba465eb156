#pragma once
/// How the trajectory designer edits a spatial scenario's reference: in a plane of the world
/// (the reference's own plane, through the initial end effector), on a planar stand-in of
/// the reference in that plane's coordinates that the planar canvas draws and edits, whose
/// edits are put back into the plane.
#include <Eigen/Core>
#include <spacearm/scenario.hpp>

namespace spacearm::ui {

using Eigen::Vector2d;
using Eigen::Vector3d;

/// A plane of the world: its origin and two orthonormal axes e₁, e₂.
struct DesignPlane {
  Vector3d origin = Vector3d::Zero(), e1 = Vector3d::UnitX(), e2 = Vector3d::UnitY();
  /// A world point's coordinates along e₁ and e₂ (its projection's).
  Vector2d inPlane(const Vector3d& p) const { return {(p - origin).dot(e1), (p - origin).dot(e2)}; }
  /// The world point of plane coordinates a.
  Vector3d world(const Vector2d& a) const { return origin + a.x() * e1 + a.y() * e2; }
  bool operator==(const DesignPlane& o) const { return origin == o.origin && e1 == o.e1 && e2 == o.e2; }
};

/// The plane of a spatial scenario's reference, with its origin at the point of the plane
/// nearest the initial end effector: a square's or circle's own (its two axes); a polyline's
/// best fit (that of SpatialReference::polyline, through the initial end effector). Throws
/// InputError unless designsInPlane(s), or if the reference cannot be made.
DesignPlane designPlaneOf(const Scenario& s);

/// Whether the designer edits s's reference on a stand-in: a spatial square, circle or
/// polyline.
bool designsInPlane(const Scenario& s);

/// A planar stand-in of s's square, circle or polyline in the plane's coordinates: the same
/// path and timing, its start the spatial reference's start (a polyline whose points leave
/// the plane: its projection, timed by the projected lengths unless its segment durations
/// are given); no arm to draw (an empty configuration) and no obstacles. Throws InputError if
/// the reference cannot be made.
Scenario planarStandIn(const Scenario& s, const DesignPlane& plane);

/// s with the stand-in's reference (as the canvas and tables edited it) put back into the
/// plane: a square or circle through its centre and axes, a polyline's waypoints with their
/// timing, each added or moved one on the plane, the others where they were. A polyline
/// whose first point is not the initial end effector gets that point as its first waypoint.
Scenario fromPlanarStandIn(const Scenario& s, const Scenario& stand_in, const DesignPlane& plane);

}  // namespace spacearm::ui
