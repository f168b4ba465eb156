#pragma once
/// The 3-D scene of a spatial system: the satellite (a box with its mass's principal
/// moments) and its solar panels, the links as cylinders between the joints, each joint as a
/// short cylinder along its axis, the end effector, its trail and the reference path, lit
/// and seen by an orbit camera. OffscreenRenderer (scene.hpp) draws it with OSMesa.
#include <spacearm/spatial.hpp>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace spacearm {
class SpatialSimulation;
}

namespace spacearm::render {

using Eigen::Vector3d;

/// What to draw: one configuration of a spatial system and the paths around it (world frame, m).
struct SpatialSceneContent {
  SpatialSystem system;
  VectorXd q;                        ///< [x, y, z, qw, qx, qy, qz, θ…] (size 7 + n)
  std::vector<Vector3d> trace;       ///< the end effector's path so far
  /// A second run's path in the overlay colour, drawn wider beneath (e.g. MSAC against NMPC).
  std::vector<Vector3d> trace_overlay;
  std::vector<Vector3d> reference;   ///< the reference path
  std::vector<Vector3d> predicted;   ///< the NMPC's predicted end-effector path
  std::vector<SphereObstacle> obstacles;  ///< keep-out spheres
  /// The links' radius (m); the paths and joints scale with it. 0: a fortieth of the reach.
  double link_radius_m = 0;
  bool satellite = true;  ///< false: the arm and the paths only (a zoomed inset)
};

/// A camera on a sphere around `target`, looking at it, the world z axis up: `azimuth_deg`
/// from the world x axis towards y, `elevation_deg` above the x-y plane, `distance_m` away.
struct OrbitView {
  double azimuth_deg = 35, elevation_deg = 25, distance_m = 6;
  Vector3d target = Vector3d::Zero();
  double field_of_view_deg = 30;  ///< vertical
};

/// "az,el" or "az,el,dist" (degrees, degrees, metres). Throws InputError naming the option
/// unless the elevation is within ±89° and the distance positive.
OrbitView parseOrbitView(const std::string& text);
/// Aims the view at the middle of the satellite, the arm and the paths, and, unless
/// `keep_distance`, moves it back until they all fit an image of the given size.
OrbitView fitOrbitView(const SpatialSceneContent& content, OrbitView view, int width_px, int height_px,
                       bool keep_distance = false);
/// Where a world point lands in the image (x right, y down, pixels); false behind the camera.
bool projectToPixel(const OrbitView& view, int width_px, int height_px, const Vector3d& p, Eigen::Vector2d& px);

/// The scene of a spatial run at time t: the plant at the last sample at or before t (the
/// end state at or after the end), the trail up to it, that sample's predicted path (an
/// NMPC's) and the whole reference path.
SpatialSceneContent spatialSceneAt(const SpatialSimulation& sim, double t);

}  // namespace spacearm::render
