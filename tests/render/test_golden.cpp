// Golden images of fixed scenes: the fraction of pixels that differ noticeably must stay
// small. On failure the actual and a diff image go to the test's output folder;
// SPACEARM_UPDATE_GOLDEN=1 rewrites the golden files instead.
#include <spacearm/scenario.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/reach.hpp>
#include <spacearm/render/scene.hpp>

#include <gtest/gtest.h>

#include "../core/test_support.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>

namespace fs = std::filesystem;
using namespace spacearm;
using namespace spacearm::render;
using spacearm::test::paperSystem;

namespace {

std::vector<Vector2d> square(const Vector2d& s, double side) {
  return {s, s + Vector2d(-side, 0), s + Vector2d(-side, -side), s + Vector2d(0, -side), s};
}

/// A smooth path near the square, as a controller's trace would be.
std::vector<Vector2d> roundedTrace(const Vector2d& s, double side, double upto, double wobble) {
  std::vector<Vector2d> out;
  const auto sq = square(s, side);
  for (double u = 0; u <= upto; u += 0.01) {
    const int seg = std::min(3, static_cast<int>(u));
    const double f = u - seg;
    Vector2d p = sq[seg] + f * (sq[seg + 1] - sq[seg]);
    p += wobble * Vector2d(std::sin(9 * u), std::cos(7 * u));
    out.push_back(p);
  }
  return out;
}

struct GoldenCase {
  std::string name;
  int w, h;
  SceneContent content;
  View view;
  Decorations deco;
};

std::vector<GoldenCase> cases() {
  std::vector<GoldenCase> out;
  {
    GoldenCase g{"paper_square", 480, 360, {}, {}, {}};
    g.content.system = paperSystem();
    g.content.q = VectorXd(5);
    g.content.q << 0.02, -0.01, 0.05, 0.52, -0.41;
    const VectorXd q0 = (VectorXd(5) << 0, 0, 0, 0.4, -0.2).finished();
    const Vector2d s = kinematics(g.content.system, q0).ee;
    g.content.reference = square(s, 0.2);
    g.content.trace = roundedTrace(s, 0.2, 1.5, 0.004);
    g.content.trace_overlay = roundedTrace(s, 0.2, 1.5, 0.012);
    g.content.predicted = {s + Vector2d(-0.2, -0.1), s + Vector2d(-0.2, -0.13), s + Vector2d(-0.2, -0.16),
                           s + Vector2d(-0.19, -0.19)};
    g.content.reach = computeReach(g.content.system, q0);
    g.view = fitView(g.content, g.w, g.h);
    g.deco.caption = "NMPC  t = 7.50 s";
    g.deco.legend = {{Palette::trace, "NMPC"}, {Palette::trace_overlay, "MSAC"}};
    out.push_back(g);
  }
  {
    GoldenCase g{"three_links_obstacles", 400, 400, {}, {}, {}};
    auto& sys = g.content.system;
    sys.satellite.mass = 40;
    sys.satellite.inertia = 3;
    sys.satellite.mount = Vector2d(0.4, 0.1);
    sys.links = {{3, 0.2, 0.7, 0.35}, {2, 0.1, 0.55, 0.27}, {1, 0.03, 0.3, 0.15}};
    sys.torque_limit = Eigen::Vector3d(40, 30, 20);
    g.content.q = VectorXd(6);
    g.content.q << -0.1, 0.2, -0.5, 0.9, -1.2, 0.7;
    g.content.obstacles = {{Vector2d(1.0, 0.9), 0.15}, {Vector2d(1.6, -0.1), 0.1}};
    g.content.reference = {Vector2d(1.3, 0.4), Vector2d(1.2, 0.1), Vector2d(0.8, -0.3)};
    g.view = fitView(g.content, g.w, g.h);
    out.push_back(g);
  }
  {
    GoldenCase g{"zoom_on_square", 320, 240, {}, {}, {}};
    g.content.system = paperSystem();
    g.content.q = VectorXd(5);
    g.content.q << 0, 0, 0, 0.4, -0.2;
    const Vector2d s = kinematics(g.content.system, g.content.q).ee;
    g.content.reference = square(s, 0.2);
    g.content.trace = roundedTrace(s, 0.2, 3.9, 0.003);
    g.view.centre = s + Vector2d(-0.1, -0.1);
    g.view.width_m = 0.5;
    out.push_back(g);
  }
  return out;
}

// Test names print the case's name rather than its bytes.
void PrintTo(const GoldenCase& g, std::ostream* os) { *os << g.name; }

fs::path goldenDir() { return fs::path(SPACEARM_SOURCE_DIR) / "tests" / "render" / "golden"; }

fs::path goldenOutputDir() {
  fs::path p = fs::path(SPACEARM_RENDER_TEST_OUTPUT) / "golden";
  fs::create_directories(p);
  return p;
}

class Golden : public ::testing::TestWithParam<GoldenCase> {};

}  // namespace

TEST_P(Golden, MatchesGoldenImage) {
  const GoldenCase& g = GetParam();
  OffscreenRenderer r(g.w, g.h);
  const Image actual = r.render(g.content, g.view, g.deco);
  const fs::path golden = goldenDir() / (g.name + ".png");
  const char* update = std::getenv("SPACEARM_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    writePng(actual, golden.string());
    GTEST_SKIP() << "golden image rewritten: " << golden;
  }
  ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; run with SPACEARM_UPDATE_GOLDEN=1 to create it";
  const Image expected = readPng(golden.string());
  ASSERT_EQ(expected.width, actual.width);
  ASSERT_EQ(expected.height, actual.height);
  // A pixel differs when a channel is off by more than 32 levels (rasterisation details
  // of anti-aliased edges move a few levels between drivers).
  Image diff = actual;
  std::size_t differing = 0;
  const std::size_t n = static_cast<std::size_t>(actual.width) * actual.height;
  for (std::size_t i = 0; i < n; ++i) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(actual.rgba[4 * i + c]) - int(expected.rgba[4 * i + c])));
    const bool bad = d > 32;
    differing += bad;
    const std::uint8_t grey = static_cast<std::uint8_t>(actual.rgba[4 * i] / 4);
    diff.rgba[4 * i] = bad ? 255 : grey;
    diff.rgba[4 * i + 1] = bad ? 0 : grey;
    diff.rgba[4 * i + 2] = bad ? 255 : grey;
    diff.rgba[4 * i + 3] = 255;
  }
  const double fraction = static_cast<double>(differing) / n;
  if (fraction > 0.005) {
    const fs::path out = goldenOutputDir();
    writePng(actual, (out / (g.name + "_actual.png")).string());
    writePng(diff, (out / (g.name + "_diff.png")).string());
    ADD_FAILURE() << g.name << ": " << fraction * 100 << "% of the pixels differ (tolerance 0.5%); actual and diff in "
                  << out;
  }
}

INSTANTIATE_TEST_SUITE_P(Scenes, Golden, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<GoldenCase>& info) { return info.param.name; });
