// The 3-D scene of a spatial system: pixels where the camera's projection puts the
// kinematics' points, the orbit view's options, and spatial snapshots.
#include <spacearm/render/report.hpp>
#include <spacearm/render/scene.hpp>
#include <spacearm/render/scene3d.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/spatial.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using namespace spacearm;
using namespace spacearm::render;

namespace {

Scenario spatialSquare() { return loadScenario(SPACEARM_SOURCE_DIR "/resources/scenarios/spatial_square.json"); }

SpatialSceneContent initialScene() {
  const Scenario s = spatialSquare();
  SpatialSceneContent c;
  c.system = *s.spatial;
  c.q = s.initial.q;
  return c;
}

/// The colour channels of 0xRRGGBBAA.
Eigen::Vector3d channels(std::uint32_t c) { return Eigen::Vector3d((c >> 24) & 0xFF, (c >> 16) & 0xFF, (c >> 8) & 0xFF); }

/// Whether the pixel's hue is that of `colour`: lighting scales a colour (and the
/// highlight adds white), so compare directions in RGB, not values.
bool hasHueOf(const Image& im, const Eigen::Vector2d& px, std::uint32_t colour) {
  const int x = static_cast<int>(px.x()), y = static_cast<int>(px.y());
  if (x < 0 || y < 0 || x >= im.width || y >= im.height) return false;
  const Eigen::Vector3d got = channels(im.pixel(x, y)), want = channels(colour);
  return got.norm() > 20 && got.normalized().dot(want.normalized()) > 0.97;
}

fs::path scratch(const std::string& name) {
  fs::path p = SPACEARM_RENDER_TEST_OUTPUT;
  fs::create_directories(p);
  return p / name;
}

}  // namespace

TEST(Scene3d, TheTargetProjectsToTheImageCentreAndTheCameraSeesAlongItsAxis) {
  OrbitView v;
  v.target = Vector3d(0.3, -0.2, 1.0);
  v.distance_m = 5;
  Eigen::Vector2d px;
  ASSERT_TRUE(projectToPixel(v, 800, 600, v.target, px));
  EXPECT_NEAR(px.x(), 400, 1e-9);
  EXPECT_NEAR(px.y(), 300, 1e-9);
  // World z is up in the image; a point behind the camera is not shown.
  ASSERT_TRUE(projectToPixel(v, 800, 600, v.target + Vector3d(0, 0, 0.5), px));
  EXPECT_LT(px.y(), 300);
  v.azimuth_deg = 0;
  v.elevation_deg = 0;
  EXPECT_FALSE(projectToPixel(v, 800, 600, v.target + Vector3d(6, 0, 0), px));
  // The camera on +x (azimuth 0) looks towards −x, so +y is on the viewer's right.
  ASSERT_TRUE(projectToPixel(v, 800, 600, v.target + Vector3d(0, 0.5, 0), px));
  EXPECT_GT(px.x(), 400);
  // The vertical field of view: a point at the edge of the 30° cone lands on the top row.
  ASSERT_TRUE(projectToPixel(v, 800, 600, v.target + Vector3d(0, 0, 5 * std::tan(15 * M_PI / 180)), px));
  EXPECT_NEAR(px.y(), 0, 1e-6);
}

TEST(Scene3d, TheEndEffectorSatelliteAndJointsAreWhereTheCameraProjectsThem) {
  SpatialSceneContent c = initialScene();
  const int w = 640, h = 480;
  const OrbitView v = fitOrbitView(c, OrbitView{}, w, h);
  OffscreenRenderer r(w, h);
  const Image im = r.render(c, v, Decorations{});
  const SpatialKinematics k = kinematics(c.system, c.q);
  Eigen::Vector2d px;
  ASSERT_TRUE(projectToPixel(v, w, h, k.ee, px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::end_effector)) << px.transpose();
  // The box's centre is hidden by its own faces: the nearest face is satellite grey.
  ASSERT_TRUE(projectToPixel(v, w, h, k.base, px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::satellite)) << px.transpose();
  ASSERT_TRUE(projectToPixel(v, w, h, 0.5 * (k.joints[2] + k.joints[3]), px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::link)) << px.transpose();
  // Everything fits: the image's border is background.
  for (int x = 0; x < w; x += 7) {
    EXPECT_EQ(im.pixel(x, h - 1), Palette::background);
    EXPECT_EQ(im.pixel(x, 0), Palette::background);
  }
  // Moving the end effector's joint moves the red pixels; the same scene renders the same.
  const Image again = r.render(c, v, Decorations{});
  EXPECT_EQ(again.rgba, im.rgba);
  c.q[7 + 1] += 0.5;
  EXPECT_NE(r.render(c, v, Decorations{}).rgba, im.rgba);
}

TEST(Scene3d, TheReferenceAndTheTrailAreDrawn) {
  SpatialSceneContent c = initialScene();
  c.link_radius_m = 0.05;  // the paths' tubes some 4 pixels wide
  c.satellite = false;
  const Vector3d a(1.0, 0.5, 2.0), b(1.0, -0.5, 2.0), d(1.0, 0.5, 1.0), e(1.0, -0.5, 1.0);
  c.reference = {a, b};
  c.trace = {d, e};
  OrbitView v;
  v.azimuth_deg = 0;
  v.elevation_deg = 0;
  v.target = Vector3d(1.0, 0, 1.5);
  v.distance_m = 4;
  OffscreenRenderer r(400, 300);
  const Image im = r.render(c, v, Decorations{});
  Eigen::Vector2d px;
  // The reference in dashes and gaps of three links' radii each: the first dash's middle
  // is drawn, the first gap's middle is not.
  const Vector3d along = (b - a).normalized();
  ASSERT_TRUE(projectToPixel(v, 400, 300, a + 1.5 * c.link_radius_m * along, px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::reference)) << px.transpose();
  ASSERT_TRUE(projectToPixel(v, 400, 300, a + 4.5 * c.link_radius_m * along, px));
  EXPECT_FALSE(hasHueOf(im, px, Palette::reference)) << px.transpose();
  ASSERT_TRUE(projectToPixel(v, 400, 300, 0.5 * (d + e), px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::trace)) << px.transpose();
}

TEST(Scene3d, AKeepOutSphereIsDrawnWhereItIsAndAsLargeAsItIs) {
  SpatialSceneContent c = initialScene();
  c.satellite = false;
  c.obstacles = {{Vector3d(1.5, 0.0, 1.0), 0.3}};
  OrbitView v;
  v.azimuth_deg = 0;
  v.elevation_deg = 0;
  v.target = Vector3d(1.5, 0, 1.0);
  v.distance_m = 4;
  OffscreenRenderer r(400, 300);
  const Image im = r.render(c, v, Decorations{});
  Eigen::Vector2d px;
  ASSERT_TRUE(projectToPixel(v, 400, 300, c.obstacles[0].centre, px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::obstacle)) << px.transpose();
  // Its silhouette's edge: inside at 0.9 of the radius, outside at 1.1 (across the view).
  ASSERT_TRUE(projectToPixel(v, 400, 300, c.obstacles[0].centre + Vector3d(0, 0.27, 0), px));
  EXPECT_TRUE(hasHueOf(im, px, Palette::obstacle)) << px.transpose();
  ASSERT_TRUE(projectToPixel(v, 400, 300, c.obstacles[0].centre + Vector3d(0, 0.33, 0), px));
  EXPECT_FALSE(hasHueOf(im, px, Palette::obstacle)) << px.transpose();
}

TEST(Scene3d, TheViewOptionIsParsedOrRefusedByName) {
  const OrbitView v = parseOrbitView("120,-30,7.5");
  EXPECT_EQ(v.azimuth_deg, 120);
  EXPECT_EQ(v.elevation_deg, -30);
  EXPECT_EQ(v.distance_m, 7.5);
  EXPECT_EQ(parseOrbitView("10,20").distance_m, 0);  // fitted
  for (const std::string bad : {"", "10", "a,b", "10,95", "10,20,0", "10,20,-1", "10,20,5,6", "10,,5", "1e999,2"}) {
    try {
      parseOrbitView(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--view"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(fitOrbitView(SpatialSceneContent{}, OrbitView{}, 100, 100), std::invalid_argument);
}

TEST(Scene3d, ASpatialSnapshotIsDrawnFromTheViewAndAPlanarOneRefusesAView) {
  const fs::path png = scratch("spatial_snapshot.png"), other = scratch("spatial_snapshot_top.png");
  fs::remove(png);
  fs::remove(other);
  Scenario s = spatialSquare();
  s.simulation.duration = 1.0;
  writeSnapshot(s, 0.5, 480, 320, png.string());
  const OrbitView top = parseOrbitView("0,80");
  writeSnapshot(s, 0.5, 480, 320, other.string(), &top);
  const Image a = readPng(png.string()), b = readPng(other.string());
  EXPECT_EQ(a.width, 480);
  EXPECT_EQ(a.height, 320);
  EXPECT_NE(a.rgba, b.rgba);
  const fs::path planar_png = scratch("planar_with_view.png");
  fs::remove(planar_png);
  EXPECT_THROW(writeSnapshot(paperScenario(), -1, 320, 240, planar_png.string(), &top), InputError);
  EXPECT_FALSE(fs::exists(planar_png));
}
