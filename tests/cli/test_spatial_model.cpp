// `spacearm-cli model` on a spatial scenario (resources/scenarios/spatial_arm.json): its
// columns checked against each other and against finite differences of its own outputs,
// and bad input refused with nothing printed.
#include <gtest/gtest.h>

#include "cli_support.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace fs = std::filesystem;
using spacearm::test::cli;
using spacearm::test::Result;
using spacearm::test::source;

namespace {

const std::string kArm = source("resources/scenarios/spatial_arm.json");
constexpr int n = 6, nq = 7 + n, nv = 6 + n;

using Vec = std::vector<double>;
using Mat = std::vector<Vec>;

/// One output row by column name.
struct Row {
  std::map<std::string, double> cells;
  double operator()(const std::string& c) const {
    auto it = cells.find(c);
    if (it == cells.end()) throw std::runtime_error("no column " + c);
    return it->second;
  }
  double at(const std::string& prefix, int i) const { return (*this)(prefix + std::to_string(i)); }
  double at(const std::string& prefix, int i, int j) const {
    return (*this)(prefix + std::to_string(i) + "_" + std::to_string(j));
  }
  Mat mass() const {
    Mat M(nv, Vec(nv));
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) M[i][j] = at("M_", i + 1, j + 1);
    return M;
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
  return cells;
}

/// A state row x,y,z,qw..qz,q1..q6,vx..wz,dq1..dq6,u1..u6 as the CSV holds it.
struct State {
  Vec q, v, u;
};

std::string csv(const std::vector<State>& states) {
  std::ostringstream os;
  os.precision(17);
  os << "x,y,z,qw,qx,qy,qz,q1,q2,q3,q4,q5,q6,vx,vy,vz,wx,wy,wz,dq1,dq2,dq3,dq4,dq5,dq6,u1,u2,u3,u4,u5,u6\n";
  for (const State& s : states) {
    std::string sep;
    for (const Vec* part : {&s.q, &s.v, &s.u})
      for (double x : *part) {
        os << sep << x;
        sep = ",";
      }
    os << "\n";
  }
  return os.str();
}

fs::path statesFile(const std::string& name) {
  return fs::temp_directory_path() / ("spacearm_spatial_" + name + "_" + std::to_string(::getpid()) + ".csv");
}

/// Runs `model` on the states (with --set options) and parses its table.
std::vector<Row> model(const std::vector<State>& states, const std::string& sets = "") {
  const fs::path f = statesFile("model");
  std::ofstream(f) << csv(states);
  const Result r = cli("model " + kArm + " --states " + f.string() + " " + sets);
  fs::remove(f);
  EXPECT_EQ(r.status, 0) << r.output;
  std::istringstream in(r.output);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    EXPECT_EQ(cells.size(), header.size());
    Row row;
    for (size_t i = 0; i < cells.size() && i < header.size(); ++i) row.cells[header[i]] = std::stod(cells[i]);
    rows.push_back(row);
  }
  EXPECT_EQ(rows.size(), states.size());
  return rows;
}

/// x for A x = b, by Gaussian elimination with partial pivoting.
Vec solve(Mat A, Vec b) {
  const int m = static_cast<int>(b.size());
  for (int k = 0; k < m; ++k) {
    int p = k;
    for (int i = k + 1; i < m; ++i)
      if (std::abs(A[i][k]) > std::abs(A[p][k])) p = i;
    std::swap(A[k], A[p]);
    std::swap(b[k], b[p]);
    for (int i = k + 1; i < m; ++i) {
      const double f = A[i][k] / A[k][k];
      for (int j = k; j < m; ++j) A[i][j] -= f * A[k][j];
      b[i] -= f * b[k];
    }
  }
  Vec x(m);
  for (int i = m - 1; i >= 0; --i) {
    double s = b[i];
    for (int j = i + 1; j < m; ++j) s -= A[i][j] * x[j];
    x[i] = s / A[i][i];
  }
  return x;
}

Vec normalized(Vec x) {
  double s = 0;
  for (double c : x) s += c * c;
  for (double& c : x) c /= std::sqrt(s);
  return x;
}

/// The rotation of the unit quaternion (w, x, y, z), row-major.
std::array<std::array<double, 3>, 3> rotation(const Vec& q) {
  const double w = q[3], x = q[4], y = q[5], z = q[6];
  return {{{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
           {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
           {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}

/// Three states: the file's initial one at rest, and two moving ones with torques.
std::vector<State> someStates() {
  State rest{{0, 0, 0, 1, 0, 0, 0, 0, 0.6, -1.2, 0, 0.6, 0}, Vec(nv, 0.0), Vec(n, 0.0)};
  State a{{0.3, -0.2, 1.0, 0, 0, 0, 0, 0.3, 0.7, -1.1, 0.4, 0.8, -0.5},
          {0.02, -0.01, 0.03, 0.01, -0.02, 0.015, 0.2, -0.1, 0.3, -0.4, 0.25, 0.5},
          {5, -3, 2, 0.5, -0.4, 0.3}};
  const Vec qa = normalized({0.9, 0.2, -0.3, 0.25});
  std::copy(qa.begin(), qa.end(), a.q.begin() + 3);
  State b{{-1.0, 0.5, 0.2, 0, 0, 0, 0, -1.3, 0.2, 1.5, -0.7, -0.9, 2.0},
          {-0.05, 0.04, 0.01, -0.03, 0.02, 0.04, -0.3, 0.4, -0.2, 0.6, -0.5, 0.1},
          {-10, 8, -4, 1, 0.7, -0.2}};
  const Vec qb = normalized({0.3, -0.6, 0.5, 0.55});
  std::copy(qb.begin(), qb.end(), b.q.begin() + 3);
  return {rest, a, b};
}

}  // namespace

TEST(SpatialModel, MassMatrixAccelerationsAndMomentaAgree) {
  const std::vector<State> states = someStates();
  const std::vector<Row> rows = model(states);
  ASSERT_EQ(rows.size(), states.size());
  ASSERT_EQ(rows[0].cells.size(), size_t(nq + nv + n + nv + nv + nv * nv + 9 + 6 * n));
  for (size_t k = 0; k < rows.size(); ++k) {
    const Row& r = rows[k];
    const State& s = states[k];
    EXPECT_EQ(r("qw"), s.q[3]) << "the inputs are echoed";
    EXPECT_EQ(r("dq6"), s.v[11]);
    const Mat M = r.mass();
    double largest = 0;
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) largest = std::max(largest, std::abs(M[i][j]));
    for (int i = 0; i < nv; ++i) {
      EXPECT_GT(M[i][i], 0) << "row " << k;
      for (int j = 0; j < i; ++j) EXPECT_NEAR(M[i][j], M[j][i], 1e-14 * largest) << "row " << k << " M_" << i + 1 << "_" << j + 1;
    }
    // The top-left block is the whole system's mass on the base's linear velocity.
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(M[i][i], 400 + 4 + 8 + 6 + 2 + 1.5 + 1.5, 1e-9);
    // The accelerations (articulated-body algorithm) solve M qacc = Q − bias (composite
    // rigid bodies and Newton–Euler), Q = [0, 0, u].
    Vec rhs(nv);
    for (int i = 0; i < nv; ++i) rhs[i] = (i < 6 ? 0.0 : s.u[i - 6]) - r.at("bias_", i + 1);
    const Vec qacc = solve(M, rhs);
    double scale = 0;
    for (double x : qacc) scale = std::max(scale, std::abs(x));
    for (int i = 0; i < nv; ++i) EXPECT_NEAR(r.at("qacc_", i + 1), qacc[i], 1e-9 * (1 + scale)) << "row " << k << " qacc_" << i + 1;
    // The momenta are M v's base rows: the linear momentum (world frame), and the angular
    // momentum about the satellite's centre of mass in its frame, which about the world
    // origin becomes R h + r × p.
    Vec Mv(nv, 0.0);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < nv; ++j) Mv[i] += M[i][j] * s.v[j];
    const double p[3] = {Mv[0], Mv[1], Mv[2]};
    const auto R = rotation(s.q);
    double L[3];
    for (int i = 0; i < 3; ++i) L[i] = R[i][0] * Mv[3] + R[i][1] * Mv[4] + R[i][2] * Mv[5];
    L[0] += s.q[1] * p[2] - s.q[2] * p[1];
    L[1] += s.q[2] * p[0] - s.q[0] * p[2];
    L[2] += s.q[0] * p[1] - s.q[1] * p[0];
    const char* pn[3] = {"px", "py", "pz"};
    const char* ln[3] = {"Lx", "Ly", "Lz"};
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r(pn[i]), p[i], 1e-10 * (1 + std::abs(p[i]))) << "row " << k;
      EXPECT_NEAR(r(ln[i]), L[i], 1e-10 * (1 + std::abs(L[i]))) << "row " << k;
    }
  }
  // At rest nothing moves but what the torques drive: zero bias and momenta.
  for (int i = 1; i <= nv; ++i) EXPECT_EQ(rows[0].at("bias_", i), 0.0);
  EXPECT_EQ(rows[0]("Lz"), 0.0);
}

TEST(SpatialModel, TheGeneralizedJacobianIsTheEndEffectorsMotionAtZeroMomentum) {
  const std::vector<State> base = someStates();
  const std::vector<Row> rows = model(base);
  const double h = 1e-6;
  const char* xn[3] = {"x_ee", "y_ee", "z_ee"};
  for (size_t k = 0; k < base.size(); ++k) {
    const Mat M = rows[k].mass();
    // Per joint rate: the base's velocity that keeps the momentum at zero (M's base rows
    // times v vanish), then the configuration ±h along that motion.
    std::vector<State> moved;
    for (int c = 0; c < n; ++c) {
      Mat Mbb(6, Vec(6));
      Vec rhs(6);
      for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) Mbb[i][j] = M[i][j];
        rhs[i] = -M[i][6 + c];
      }
      const Vec vb = solve(Mbb, rhs);
      const Vec& q = base[k].q;
      // q̇ of the quaternion: ½ q ⊗ (0, ω_body).
      const double w = q[3], x = q[4], y = q[5], z = q[6], a = vb[3], b = vb[4], g = vb[5];
      const double dquat[4] = {0.5 * (-x * a - y * b - z * g), 0.5 * (w * a + y * g - z * b), 0.5 * (w * b + z * a - x * g),
                               0.5 * (w * g + x * b - y * a)};
      for (const double sign : {1.0, -1.0}) {
        State s{q, Vec(nv, 0.0), Vec(n, 0.0)};
        for (int i = 0; i < 3; ++i) s.q[i] += sign * h * vb[i];
        for (int i = 0; i < 4; ++i) s.q[3 + i] += sign * h * dquat[i];
        const Vec unit = normalized(Vec(s.q.begin() + 3, s.q.begin() + 7));
        std::copy(unit.begin(), unit.end(), s.q.begin() + 3);
        s.q[7 + c] += sign * h;
        moved.push_back(s);
      }
    }
    const std::vector<Row> fd = model(moved);
    ASSERT_EQ(fd.size(), size_t(2 * n));
    for (int c = 0; c < n; ++c)
      for (int i = 0; i < 3; ++i) {
        const double rate = (fd[2 * c](xn[i]) - fd[2 * c + 1](xn[i])) / (2 * h);
        EXPECT_NEAR(rows[k].at("Jstar_", i + 1, c + 1), rate, 1e-7) << "state " << k << " row " << i + 1 << " joint " << c + 1;
      }
  }
  // The angular rows: a tool point moved by d (world frame) on the last link moves at
  // v + ω × d, for any d, so the linear rows of J* differ by the angular rows × d.
  const double offsets[3][3] = {{0.2, 0, 0.15}, {0, 0.2, 0.15}, {0, 0, 0.35}};
  for (const auto& o : offsets) {
    std::ostringstream set;
    set << "--set 'system.ee=[" << o[0] << "," << o[1] << "," << o[2] << "]'";
    const std::vector<Row> other = model(base, set.str());
    for (size_t k = 0; k < base.size(); ++k) {
      double d[3];
      for (int i = 0; i < 3; ++i) d[i] = other[k](xn[i]) - rows[k](xn[i]);
      for (int c = 1; c <= n; ++c) {
        const double w[3] = {rows[k].at("Jstar_", 4, c), rows[k].at("Jstar_", 5, c), rows[k].at("Jstar_", 6, c)};
        const double cross[3] = {w[1] * d[2] - w[2] * d[1], w[2] * d[0] - w[0] * d[2], w[0] * d[1] - w[1] * d[0]};
        for (int i = 0; i < 3; ++i)
          EXPECT_NEAR(other[k].at("Jstar_", i + 1, c) - rows[k].at("Jstar_", i + 1, c), cross[i], 1e-12)
              << "state " << k << " joint " << c << " offset " << set.str();
        // Moving the tool point changes nothing of the rotation.
        for (int i = 4; i <= 6; ++i) EXPECT_EQ(other[k].at("Jstar_", i, c), rows[k].at("Jstar_", i, c));
      }
    }
  }
}

TEST(SpatialModel, BadInputExitsTwoNamingTheRowAndPrintsNoTable) {
  const fs::path f = statesFile("bad");
  const std::string good = csv(someStates());
  const std::pair<std::string, std::string> cases[] = {
      // a planar row's 12 columns
      {"0,0,0,0.4,-0.2,0,0,0,0,0,1,0\n", ":1: expected 31 columns, got 12"},
      // the second data row's quaternion of norm 1.1
      {good.substr(0, good.find('\n', good.find('\n') + 1) + 1) +
           "0,0,0,1.1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n",
       "data row 2, columns qw,qx,qy,qz: expected a unit quaternion (norm 1 within 1e-9), got norm 1.1"},
      {"0,0,0,1,0,0,1e-8,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n0,0,0,1,0,0,0.0001,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n",
       "data row 2, columns qw,qx,qy,qz"},
      {"0,0,0,1,0,0,0,0,0,0,0,0,0,0,nan,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n", "data row 1, column vy: expected a finite number"},
      {"0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,inf\n", "data row 1, column u6: expected a finite number"},
      {csv({}) + "0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n0,0,0,1,0,0,0,0,0,0,zero,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n",
       ":3: expected numbers"},
  };
  for (const auto& [text, named] : cases) {
    std::ofstream(f) << text;
    const Result r = cli("model " + kArm + " --states " + f.string());
    EXPECT_EQ(r.status, 2) << text;
    EXPECT_NE(r.output.find(named), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(f.string()), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("qacc_1"), std::string::npos) << "a table was printed: " << r.output;
  }
  fs::remove(f);
  // A spatial scenario whose controller its arm does not admit (the default NMPC, six joints
  // for three coordinates and no torque weight) is not run, and its results folder is not made.
  const fs::path out = fs::temp_directory_path() / ("spacearm_spatial_run_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const Result run = cli("run " + kArm + " --out " + out.string());
  EXPECT_EQ(run.status, 2) << run.output;
  EXPECT_NE(run.output.find("controller.weights: an arm of 6 joints tracking 3 weighted coordinates"), std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(out));
}
