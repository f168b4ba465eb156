#pragma once
/// Lit triangles of the 3-D scene in world coordinates, and the camera that projects them.
#include <spacearm/render/scene3d.hpp>

#include <Eigen/Core>

#include <cstdint>
#include <optional>
#include <vector>

namespace spacearm::render::detail {

/// Interleaved x, y, z, nx, ny, nz, r, g, b, a per vertex; a zero normal is drawn unlit.
class Mesh3d {
 public:
  static constexpr int kFloats = 10;
  const std::vector<float>& data() const { return data_; }
  std::size_t vertices() const { return data_.size() / kFloats; }

  void triangle(const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& normal, std::uint32_t colour);
  /// A vertex with its own normal (smooth shading across a curved surface).
  struct Corner {
    Vector3d position, normal;
  };
  /// The quadrilateral a, b, c, d as two triangles.
  void quad(const Corner& a, const Corner& b, const Corner& c, const Corner& d, std::uint32_t colour);
  /// A box of half-extents `half` along the columns of R, centred at c.
  void box(const Vector3d& c, const Eigen::Matrix3d& R, const Vector3d& half, std::uint32_t colour);
  /// A closed cylinder from a to b.
  void cylinder(const Vector3d& a, const Vector3d& b, double radius, std::uint32_t colour, int sides = 24);
  void sphere(const Vector3d& c, double radius, std::uint32_t colour, int slices = 20, int stacks = 12);
  /// A tube along a polyline, with a sphere at every bend so that it reads as one line.
  void tube(const std::vector<Vector3d>& points, double radius, std::uint32_t colour);
  /// The same tube in dashes of length `dash` with gaps of `gap` along the polyline.
  void dashedTube(const std::vector<Vector3d>& points, double radius, double dash, double gap, std::uint32_t colour);

 private:
  void vertex(const Vector3d& p, const Vector3d& n, std::uint32_t colour);
  std::vector<float> data_;
};

/// The scene's triangles: satellite, panels, links, joints, end effector, trail, reference.
Mesh3d spatialSceneMesh(const SpatialSceneContent& content);
/// Clip coordinates of world points for an image of the given size (OpenGL conventions).
Eigen::Matrix4d viewProjection(const OrbitView& view, int width_px, int height_px);
/// The camera's position in the world.
Vector3d eyePosition(const OrbitView& view);
/// `view` aimed at the points' middle and, unless keep_distance, as close as keeps them all
/// inside an image of the given size with a margin.
OrbitView fitToPoints(const std::vector<Vector3d>& points, OrbitView view, int width_px, int height_px,
                      bool keep_distance);
/// A zoomed view of the reference path and the trail for an inset: nullopt when there is no
/// path or it already spans a good part of the main view.
std::optional<OrbitView> insetOrbitView(const SpatialSceneContent& content, const OrbitView& main, int main_w,
                                        int main_h, int inset_w, int inset_h);
/// The scene's characteristic thickness: the links' radius (m).
double linkRadius(const SpatialSceneContent& content);

}  // namespace spacearm::render::detail
