// Pixels of rendered scenes against the kinematics, and golden images of fixed scenes.
#include <spacearm/scenario.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/render/scene.hpp>

#include <Eigen/Geometry>
#include "plot.hpp"

#include <gtest/gtest.h>

#include "../core/test_support.hpp"

#include <cmath>
#include <tuple>
#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;
using namespace spacearm;
using namespace spacearm::render;
using spacearm::test::paperSystem;

namespace {

SystemParams threeLinkSystem() {
  SystemParams sys;
  sys.satellite.mass = 40;
  sys.satellite.inertia = 3;
  sys.satellite.mount = Vector2d(0.4, 0.1);
  sys.links = {{3, 0.2, 0.7, 0.35}, {2, 0.1, 0.55, 0.27}, {1, 0.03, 0.3, 0.15}};
  sys.torque_limit = Eigen::Vector3d(40, 30, 20);
  return sys;
}

VectorXd config(std::initializer_list<double> v) {
  VectorXd q(static_cast<int>(v.size()));
  int i = 0;
  for (double x : v) q[i++] = x;
  return q;
}

/// Largest difference over the colour channels of two 0xRRGGBBAA values.
int channelDiff(std::uint32_t a, std::uint32_t b) {
  int d = 0;
  for (int s = 8; s <= 24; s += 8) d = std::max(d, std::abs(int((a >> s) & 0xFF) - int((b >> s) & 0xFF)));
  return d;
}

::testing::AssertionResult hasColour(const Image& im, const Vector2d& px, std::uint32_t want, int tol = 6) {
  const int x = static_cast<int>(std::floor(px.x())), y = static_cast<int>(std::floor(px.y()));
  if (x < 0 || y < 0 || x >= im.width || y >= im.height)
    return ::testing::AssertionFailure() << "pixel (" << x << ", " << y << ") outside the image";
  const std::uint32_t got = im.pixel(x, y);
  if (channelDiff(got, want) <= tol) return ::testing::AssertionSuccess();
  char buf[96];
  std::snprintf(buf, sizeof buf, "pixel (%d, %d) is 0x%08X, expected 0x%08X", x, y, got, want);
  return ::testing::AssertionFailure() << buf;
}

Decorations bare() {
  Decorations d;
  d.grid = false;
  d.scale_bar = false;
  return d;
}

fs::path outputDir() {
  fs::path p = SPACEARM_RENDER_TEST_OUTPUT;
  fs::create_directories(p);
  return p;
}

}  // namespace

TEST(Scene, WorldToPixelRoundTrip) {
  View v;
  v.centre = Vector2d(0.5, -0.25);
  v.width_m = 4.0;
  const Vector2d p(1.3, 0.7);
  const Vector2d px = worldToPixel(v, 800, 600, p);
  EXPECT_TRUE(pixelToWorld(v, 800, 600, px).isApprox(p, 1e-12));
  EXPECT_NEAR(worldToPixel(v, 800, 600, v.centre).x(), 400.0, 1e-12);
  EXPECT_NEAR(worldToPixel(v, 800, 600, v.centre).y(), 300.0, 1e-12);
  // y up in the world is up in the image.
  EXPECT_LT(worldToPixel(v, 800, 600, v.centre + Vector2d(0, 1)).y(), 300.0);
}

TEST(Scene, LinksAndEndEffectorWhereKinematicsSays) {
  for (const auto& [sys, q] : {std::pair{paperSystem(), config({0.0, 0.0, 0.0, 0.4, -0.2})},
                               std::pair{paperSystem(), config({0.1, -0.2, 0.6, -0.9, 1.4})},
                               std::pair{threeLinkSystem(), config({-0.2, 0.3, -0.4, 0.8, -1.1, 0.9})}}) {
    SceneContent c;
    c.system = sys;
    c.q = q;
    const int W = 640, H = 480;
    const View view = fitView(c, W, H);
    OffscreenRenderer r(W, H);
    const Image im = r.render(c, view, bare());
    ASSERT_EQ(im.width, W);
    ASSERT_EQ(im.height, H);
    const Kinematics k = kinematics(sys, q);
    const int n = sys.joints();
    for (int i = 0; i < n; ++i) {
      const Vector2d a = k.joints[i], b = i + 1 < n ? k.joints[i + 1] : k.ee;
      for (double s : {0.3, 0.45, 0.6, 0.75}) {
        const Vector2d p = a + s * (b - a);
        EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, p), Palette::link)) << "link " << i + 1 << " at s = " << s;
      }
    }
    EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, k.ee), Palette::end_effector)) << "end effector";
    // Away from the arm and the satellite: the background. Points beside the middle of
    // each link, 0.25 m off to either side, and the corners of the view.
    for (int i = 0; i < n; ++i) {
      const Vector2d a = k.joints[i], b = i + 1 < n ? k.joints[i + 1] : k.ee;
      const Vector2d mid = 0.5 * (a + b), nrm = Vector2d(-(b - a).y(), (b - a).x()).normalized();
      for (double side : {-1.0, 1.0}) {
        const Vector2d p = mid + side * 0.25 * nrm;
        // Skip points that fall on the satellite or on another link.
        const double b = 2 * std::max(std::abs(sys.satellite.mount.x()), std::abs(sys.satellite.mount.y()));
        const Eigen::Rotation2Dd toBody(-k.base_angle);
        const Vector2d pb = toBody * (p - k.base);
        if (std::abs(pb.x()) < 0.5 * b + 0.05 && std::abs(pb.y()) < 1.55 * b + 0.05) continue;
        bool nearArm = false;
        for (int j = 0; j < n; ++j) {
          const Vector2d a2 = k.joints[j], b2 = j + 1 < n ? k.joints[j + 1] : k.ee;
          const double t = std::clamp((p - a2).dot(b2 - a2) / (b2 - a2).squaredNorm(), 0.0, 1.0);
          nearArm |= (a2 + t * (b2 - a2) - p).norm() < 0.1;
        }
        if (nearArm) continue;
        EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, p), Palette::background, 2)) << "beside link " << i + 1;
      }
    }
    for (const auto& corner : {Vector2d(2, 2), Vector2d(W - 3, 2), Vector2d(2, H - 3), Vector2d(W - 3, H - 3)})
      EXPECT_TRUE(hasColour(im, corner, Palette::background, 2)) << "corner";
  }
}

TEST(Scene, ObstacleWhereItIs) {
  SceneContent c;
  c.system = paperSystem();
  c.q = config({0.0, 0.0, 0.0, 0.4, -0.2});
  c.obstacles = {{Vector2d(1.1, 0.9), 0.08}, {Vector2d(0.9, -0.7), 0.12}};
  const int W = 500, H = 500;
  const View view = fitView(c, W, H);
  OffscreenRenderer r(W, H);
  const Image im = r.render(c, view, bare());
  for (const auto& o : c.obstacles) {
    EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, o.centre), Palette::obstacle));
    for (double a = 0; a < 6.28; a += 0.8) {
      const Vector2d dir(std::cos(a), std::sin(a));
      EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, o.centre + 0.6 * o.radius * dir), Palette::obstacle));
      EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, o.centre + 1.6 * o.radius * dir), Palette::background, 2));
    }
  }
}

TEST(Scene, PathsAreDrawn) {
  SceneContent c;
  c.system = paperSystem();
  c.q = config({0.0, 0.0, 0.0, 0.4, -0.2});
  const Vector2d s = kinematics(c.system, c.q).ee;
  c.trace = {s + Vector2d(0, 0.3), s + Vector2d(-0.4, 0.3)};
  c.trace_overlay = {s + Vector2d(0, 0.45), s + Vector2d(-0.4, 0.45)};
  c.predicted = {s + Vector2d(0, 0.6), s + Vector2d(-0.4, 0.6)};
  const int W = 600, H = 450;
  const View view = fitView(c, W, H);
  OffscreenRenderer r(W, H);
  const Image im = r.render(c, view, bare());
  EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, s + Vector2d(-0.13, 0.3)), Palette::trace, 12));
  EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, s + Vector2d(-0.13, 0.45)), Palette::trace_overlay, 12));
  EXPECT_TRUE(hasColour(im, worldToPixel(view, W, H, s + Vector2d(-0.4, 0.6)), Palette::predicted, 12));
}

TEST(Scene, RendererIsReusableAndDeterministic) {
  SceneContent c;
  c.system = paperSystem();
  c.q = config({0.0, 0.0, 0.0, 0.4, -0.2});
  OffscreenRenderer r(320, 240);
  const View v = fitView(c, 320, 240);
  const Image a = r.render(c, v);
  c.q[3] = 1.0;
  const Image b = r.render(c, v);
  c.q[3] = 0.4;
  const Image a2 = r.render(c, v);
  EXPECT_EQ(a.rgba, a2.rgba);
  EXPECT_NE(a.rgba, b.rgba);
  // Two renderers alive on one thread do not disturb each other.
  OffscreenRenderer other(100, 80);
  (void)other.render(c, fitView(c, 100, 80));
  EXPECT_EQ(r.render(c, v).rgba, a.rgba);
}

TEST(Scene, BadSizeIsInputError) {
  EXPECT_THROW(OffscreenRenderer(0, 100), InputError);
  EXPECT_THROW(OffscreenRenderer(100, -1), InputError);
  EXPECT_THROW(OffscreenRenderer(100000, 100), InputError);
}

TEST(Scene, WrongConfigurationSizeThrows) {
  SceneContent c;
  c.system = paperSystem();
  c.q = VectorXd::Zero(3);
  OffscreenRenderer r(64, 64);
  EXPECT_THROW(r.render(c, View{}), std::invalid_argument);
}

TEST(Png, EncodeDecodeRoundTrip) {
  Image im;
  im.width = 37;
  im.height = 21;
  im.rgba.resize(37 * 21 * 4);
  for (std::size_t i = 0; i < im.rgba.size(); ++i) im.rgba[i] = static_cast<std::uint8_t>((i * 7919) % 251);
  const Image back = decodePng(encodePng(im));
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 21);
  EXPECT_EQ(back.rgba, im.rgba);
  EXPECT_THROW(decodePng("not a png"), InputError);
}

TEST(Png, WriteIsAtomicAndFailsCleanly) {
  const fs::path dir = outputDir() / "png_write";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Image im;
  im.width = im.height = 4;
  im.rgba.assign(64, 200);
  writePng(im, (dir / "a.png").string());
  EXPECT_EQ(readPng((dir / "a.png").string()).rgba, im.rgba);
  EXPECT_THROW(writePng(im, (dir / "missing" / "b.png").string()), InputError);
  EXPECT_THROW(writePng(im, dir.string()), InputError);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1) << "a temporary file was left behind";
}

TEST(Plot, EveryAxisGetsAtLeastThreeRoundTicksInsideItsRange) {
  // ±3.2 N m with about three ticks: a step of 5 would leave 0 alone.
  for (const auto& [lo, hi, target] : std::vector<std::tuple<double, double, int>>{
           {-3.2, 3.2, 3}, {-3.2, 3.2, 6}, {0.0, 22.0, 7}, {-2.5, 2.5, 2}, {1.18, 1.19, 3}, {-1e-4, 3e-4, 3}}) {
    const std::vector<double> t = render::detail::niceTicks(lo, hi, target);
    ASSERT_GE(t.size(), 3u) << lo << " " << hi;
    const double step = t[1] - t[0];
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-9));
    EXPECT_TRUE(std::abs(mantissa - 1) < 1e-6 || std::abs(mantissa - 2) < 1e-6 || std::abs(mantissa - 5) < 1e-6) << step;
    for (std::size_t i = 0; i < t.size(); ++i) {
      EXPECT_GE(t[i], lo - 1e-9 * step);
      EXPECT_LE(t[i], hi + 1e-9 * step);
      if (i) {
        EXPECT_NEAR(t[i] - t[i - 1], step, 1e-9 * step);
      }
    }
  }
}
