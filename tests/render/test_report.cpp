// The snapshot and report writers: files that parse, pages as laid out, links that resolve,
// and bad input refused with InputError and nothing left behind.
#include <spacearm/controller.hpp>
#include <spacearm/dynamics.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/render/report.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/spatial_simulation.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using namespace spacearm;
using namespace spacearm::render;

namespace {

/// A plain end-effector PD through the manipulator Jacobian's transpose: enough to give
/// the report realistic runs without depending on the product's controllers.
class EePd : public Controller {
 public:
  EePd(SystemParams sys, double kp, double kd) : sys_(std::move(sys)), kp_(kp), kd_(kd) {}
  std::string name() const override { return "test_pd"; }
  ControlOutput compute(const ControlInput& in) override {
    const State& x = *in.state;
    const ReferencePoint& r = in.preview->front();
    const Vector2d e = r.p - endEffector(sys_, x.q);
    const Vector2d de = r.v - endEffectorVelocity(sys_, x.q, x.v);
    const MatrixXd J = manipulatorJacobian(sys_, x.q).topRows(2);
    ControlOutput out;
    out.torque = J.transpose() * (kp_ * e + kd_ * de);
    return out;
  }

 private:
  SystemParams sys_;
  double kp_, kd_;
};

Scenario paper() { return loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/paper_square.json"); }

fs::path freshDir(const std::string& name) {
  fs::path p = fs::path(SPACEARM_RENDER_TEST_OUTPUT) / name;
  fs::remove_all(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// What a command printed (stdout and stderr) and its exit status.
std::pair<std::string, int> shell(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return {"popen failed", -1};
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p)) out += buf;
  return {out, pclose(p)};
}

/// The page count poppler's pdfinfo reads from the file (-1 if it cannot).
int countPages(const fs::path& pdf) {
  const auto [out, status] = shell("pdfinfo '" + pdf.string() + "'");
  std::smatch m;
  if (status != 0 || !std::regex_search(out, m, std::regex("Pages:\\s+(\\d+)"))) return -1;
  return std::stoi(m[1]);
}

/// A millimetre figure as the report's tables print it.
std::string fmtFixed(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f", v);
  return b;
}

/// The text poppler's pdftotext gets back from the file (UTF-8).
std::string pdfText(const fs::path& pdf) { return shell("pdftotext -enc UTF-8 '" + pdf.string() + "' -").first; }

/// The local files an HTML page references (src= and href= values that are not data:,
/// http(s): or fragment links).
std::vector<std::string> localReferences(const std::string& html) {
  // Plain search: std::regex recurses per character and overflows on long data: URIs.
  std::vector<std::string> out;
  for (const std::string attr : {"src=\"", "href=\""}) {
    for (std::size_t at = html.find(attr); at != std::string::npos; at = html.find(attr, at + 1)) {
      const std::size_t begin = at + attr.size(), end = html.find('"', begin);
      if (end == std::string::npos) break;
      const std::string v = html.substr(begin, end - begin);
      if (v.rfind("data:", 0) == 0 || v.rfind("http://", 0) == 0 || v.rfind("https://", 0) == 0 || v.rfind("#", 0) == 0)
        continue;
      out.push_back(v);
    }
  }
  return out;
}

struct Runs {
  std::vector<SimulationResult> results;
  std::vector<ReportRun> runs;
};

Runs twoRuns(const Scenario& sc) {
  Runs r;
  for (const double kp : {400.0, 4000.0}) {
    Simulation sim(sc, std::make_unique<EePd>(sc.system, kp, kp == 400.0 ? 40.0 : 150.0));
    sim.run();
    r.results.push_back(sim.result());
  }
  r.runs = {{"PD gentle", &r.results[0]}, {"PD stiff", &r.results[1]}};
  return r;
}

}  // namespace

TEST(Snapshot, ParseSize) {
  EXPECT_EQ(parseSize("800x600"), std::make_pair(800, 600));
  EXPECT_EQ(parseSize("64X48"), std::make_pair(64, 48));
  for (const char* bad : {"", "800", "800x", "x600", "0x600", "800x-1", "8x8", "9000x100", "80.5x60", "axb"})
    EXPECT_THROW(parseSize(bad), InputError) << bad;
}

TEST(Snapshot, InitialStatePutsTheArmWhereKinematicsSays) {
  const Scenario sc = paper();
  const fs::path dir = freshDir("snapshot_initial");
  fs::create_directories(dir);
  const fs::path png = dir / "initial.png";
  writeSnapshot(sc, -1, 640, 480, png.string());
  const Image im = readPng(png.string());
  ASSERT_EQ(im.width, 640);
  ASSERT_EQ(im.height, 480);
  // The same scene and view as the writer's.
  Simulation sim(sc);
  const SceneContent c = sceneAt(sim.result(), -1);
  const View v = fitView(c, 640, 480);
  const Kinematics k = kinematics(sc.system, sc.initial.q);
  auto at = [&](const Vector2d& p) {
    const Vector2d px = worldToPixel(v, 640, 480, p);
    return im.pixel(static_cast<int>(px.x()), static_cast<int>(px.y()));
  };
  EXPECT_EQ(at(0.5 * (k.joints[0] + k.joints[1])), Palette::link);
  EXPECT_EQ(at(0.5 * (k.joints[1] + k.ee)), Palette::link);
  EXPECT_EQ(at(k.ee), Palette::end_effector);
}

TEST(Snapshot, LaterTimeShowsAMovedArm) {
  // The open-loop torques (the NMPC's on the square) move the arm 0.12 m within 3 s.
  const Scenario pulse = loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/paper_square_open_loop.json");
  const fs::path dir = freshDir("snapshot_later");
  fs::create_directories(dir);
  writeSnapshot(pulse, -1, 320, 240, (dir / "a.png").string());
  writeSnapshot(pulse, 3.0, 320, 240, (dir / "b.png").string());
  EXPECT_NE(readPng((dir / "a.png").string()).rgba, readPng((dir / "b.png").string()).rgba);
}

TEST(Snapshot, BadSizeOrPathIsInputErrorAndWritesNothing) {
  const Scenario sc = paper();
  const fs::path dir = freshDir("snapshot_bad");
  fs::create_directories(dir);
  EXPECT_THROW(writeSnapshot(sc, -1, 0, 100, (dir / "a.png").string()), InputError);
  EXPECT_THROW(writeSnapshot(sc, -1, 100, 5000, (dir / "a.png").string()), InputError);
  EXPECT_THROW(writeSnapshot(sc, -1, 100, 100, (dir / "missing" / "a.png").string()), InputError);
  EXPECT_THROW(writeSnapshot(sc, -1, 100, 100, dir.string()), InputError);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(Report, TwoRunsGivePdfWithExpectedPagesAndSelfContainedHtml) {
  const Scenario sc = paper();
  Runs r = twoRuns(sc);
  const fs::path dir = freshDir("report_two_runs") / "nested";
  const ReportFiles files = writeReport(dir.string(), sc, r.runs);
  ASSERT_TRUE(fs::exists(dir / "report.html"));
  ASSERT_TRUE(fs::exists(dir / "report.pdf"));
  EXPECT_EQ(fs::path(files.pdf), dir / "report.pdf");

  const std::string pdf = slurp(dir / "report.pdf");
  EXPECT_EQ(pdf.rfind("%PDF-1.4", 0), 0u);
  EXPECT_NE(pdf.find("%%EOF", pdf.size() - 8), std::string::npos);
  // Summary and metrics; parameters; path and error; torques and controller time; snapshots.
  EXPECT_EQ(files.pdf_pages, 5);
  const auto [info, infoStatus] = shell("pdfinfo '" + (dir / "report.pdf").string() + "'");
  EXPECT_EQ(infoStatus, 0) << info;
  EXPECT_TRUE(std::regex_search(info, std::regex("Pages:\\s+5\\n"))) << info;
  EXPECT_EQ(info.find("Syntax Error"), std::string::npos) << info;
  // Every font is embedded and maps back to Unicode (pdffonts' "emb" and "uni" columns).
  const auto [fonts, fontsStatus] = shell("pdffonts '" + (dir / "report.pdf").string() + "'");
  EXPECT_EQ(fontsStatus, 0) << fonts;
  std::istringstream rows(fonts);
  int fontRows = 0;
  for (std::string row; std::getline(rows, row);) {
    if (row.rfind("name", 0) == 0 || row.rfind("----", 0) == 0 || row.empty()) continue;
    ++fontRows;
    EXPECT_TRUE(std::regex_search(row, std::regex("\\byes\\s+(yes|no)\\s+yes\\s+\\d+\\s+\\d+\\s*$"))) << row;
  }
  EXPECT_GE(fontRows, 1) << fonts;
  // The snapshots are in it as images.
  const auto [images, imagesStatus] = shell("pdfimages -list '" + (dir / "report.pdf").string() + "'");
  EXPECT_EQ(imagesStatus, 0) << images;
  EXPECT_GE(std::count(images.begin(), images.end(), '\n'), 2 + 3) << images;  // two header lines, a snapshot a corner

  const std::string html = slurp(dir / "report.html");
  EXPECT_NE(html.find("<svg"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  EXPECT_NE(html.find("PD gentle"), std::string::npos);
  // The square has corners: the headline compares the corner error, and the table has it.
  EXPECT_NE(html.find("Best tracking at the corners (\xC2\xB1" "0.5 s)"), std::string::npos);
  EXPECT_NE(html.find("Corner RMS error"), std::string::npos);
  // Inline SVG plots: every tag's attribute quotes balance (a cheap well-formedness check).
  int svgs = 0;
  for (std::size_t at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) {
    ++svgs;
    const std::size_t end = html.find("</svg>", at);
    ASSERT_NE(end, std::string::npos);
    for (std::size_t t = html.find('<', at); t < end; t = html.find('<', t + 1)) {
      const std::size_t close = html.find('>', t);
      EXPECT_EQ(std::count(html.begin() + t, html.begin() + close, '"') % 2, 0) << html.substr(t, close - t);
    }
  }
  EXPECT_GE(svgs, 4);
  const auto refs = localReferences(html);
  EXPECT_FALSE(refs.empty());  // the link to the PDF
  for (const auto& ref : refs) EXPECT_TRUE(fs::exists(dir / ref)) << "the HTML references a missing file: " << ref;
  // Only the two reports in the folder: no temporary files.
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2);
}

TEST(Report, OneRunWithManyJointsStillLaysOut) {
  Scenario sc = paper();
  sc.simulation.duration = 4.0;
  Simulation sim(sc, std::make_unique<EePd>(sc.system, 400, 40));
  sim.run();
  const fs::path dir = freshDir("report_one_run");
  const SimulationResult run = sim.result();
  const ReportFiles files = writeReport(dir.string(), sc, {{"PD", &run}});
  EXPECT_EQ(countPages(files.pdf), files.pdf_pages);
  EXPECT_GE(files.pdf_pages, 5);
}

TEST(Report, UnwritableFolderIsInputErrorAndLeavesNothing) {
  const Scenario sc = paper();
  Scenario shortSc = sc;
  shortSc.simulation.duration = 1.0;
  Simulation sim(shortSc, std::make_unique<EePd>(sc.system, 400, 40));
  sim.run();
  const SimulationResult run = sim.result();
  const fs::path base = freshDir("report_unwritable");
  fs::create_directories(base);
  // A folder below a regular file cannot be made.
  std::ofstream(base / "file") << "x";
  EXPECT_THROW(checkReportDir((base / "file" / "out").string()), InputError);
  EXPECT_NO_THROW(checkReportDir((base / "new" / "deeper").string()));
  EXPECT_FALSE(fs::exists(base / "new"));
  EXPECT_THROW(writeReport((base / "file" / "out").string(), shortSc, {{"PD", &run}}), InputError);
  // A report.pdf that is a folder: the PDF cannot be put in place, and the HTML must not
  // be left alone either.
  fs::create_directories(base / "blocked" / "report.pdf");
  EXPECT_THROW(writeReport((base / "blocked").string(), shortSc, {{"PD", &run}}), InputError);
  int entries = 0;
  for (const auto& e : fs::recursive_directory_iterator(base)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 3) << "only the file, the folder and its report.pdf folder should exist";
  EXPECT_THROW(writeReport((base / "x").string(), shortSc, {}), InputError);
  EXPECT_FALSE(fs::exists(base / "x"));
}

TEST(Report, RunThatNeverStartedStillGivesAReport) {
  Scenario sc = paper();
  Simulation idle(sc, std::make_unique<EePd>(sc.system, 400, 40));
  Scenario shortSc = sc;
  shortSc.simulation.duration = 2.0;
  Simulation ran(shortSc, std::make_unique<EePd>(sc.system, 400, 40));
  ran.run();
  const fs::path dir = freshDir("report_idle");
  const SimulationResult idle_run = idle.result(), ran_run = ran.result();
  const ReportFiles files = writeReport(dir.string(), sc, {{"idle", &idle_run}, {"ran", &ran_run}});
  EXPECT_EQ(countPages(files.pdf), files.pdf_pages);
  EXPECT_NE(slurp(files.html).find("no (stopped)"), std::string::npos);
}

TEST(Report, ListsTheControllersDeclaredSettingsWithTheirGreekIntactInThePdf) {
  Scenario sc = paper();
  sc.controller.type = "msac";
  sc.controller.msac.jacobian = "geometric_transpose";
  sc.simulation.duration = 1.0;
  Runs r = twoRuns(sc);
  r.runs[0].label = "MSAC J_Mᵀ";
  r.runs[1].label = "MSAC J_Dyn⁻¹";
  const fs::path dir = freshDir("report_settings");
  writeReport(dir.string(), sc, r.runs);
  const std::string html = slurp(dir / "report.html");
  // Every MSAC setting the scenario declares, by its label, and no NMPC one.
  for (const Parameter& p : scenarioParameters()) {
    if (p.group != "MSAC") continue;
    EXPECT_NE(html.find(p.label), std::string::npos) << p.key;
  }
  EXPECT_EQ(html.find("Horizon T"), std::string::npos);
  EXPECT_NE(html.find("geometric_transpose"), std::string::npos);
  // The PDF gives back every character it was written with: Greek, ᵀ and ⁻¹.
  const std::string text = pdfText(dir / "report.pdf");
  EXPECT_NE(text.find("Γ_pP"), std::string::npos) << text;
  EXPECT_NE(text.find("σ-modification"), std::string::npos);
  EXPECT_NE(text.find("MSAC J_Mᵀ"), std::string::npos);
  EXPECT_NE(text.find("MSAC J_Dyn⁻¹"), std::string::npos);
  EXPECT_EQ(text.find('?'), std::string::npos);
}

TEST(Report, ASpatialRunIsDrawnInItsReferencePlaneWithItsSystemAndThreeDimensionalSnapshots) {
  Scenario sc = loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/spatial_square_msac.json");
  sc.simulation.duration = 6.0;  // the first side and its corner at 5 s
  SpatialSimulation gentle(sc);
  Scenario stiff_sc = sc;
  stiff_sc.controller.msac.gains.kp0 *= 4;
  SpatialSimulation stiff(stiff_sc);
  gentle.run();
  stiff.run();
  const fs::path dir = freshDir("report_spatial");
  const ReportFiles files =
      writeReport(dir.string(), sc, {{"gentle", nullptr, &gentle}, {"stiff", nullptr, &stiff}});
  EXPECT_EQ(countPages(files.pdf), files.pdf_pages);
  const std::string text = pdfText(files.pdf);
  // The 3-D system: the six inertia entries, each link's origin and axis, the 3-D state.
  for (const std::string expected :
       {"Satellite inertia [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]", "[113.3, 113.3, 96, 0, 0, 0]", "Joint origin [m]",
        "Initial q = [x, y, z, qw, qx, qy, qz, θ_1 …]", "e₁ = (0, 1, 0)", "e₂ = (0, 0, 1)", "distance from the plane [mm]",
        "e₁ [m]", "e₂ [m]"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected << "\n" << text;
  EXPECT_EQ(text.find('?'), std::string::npos);
  // A snapshot per run at the start, the first corner and the end.
  const auto [images, status] = shell("pdfimages -list '" + files.pdf + "'");
  EXPECT_EQ(status, 0) << images;
  EXPECT_EQ(std::count(images.begin(), images.end(), '\n'), 2 + 2 * 3) << images;
  // The tracking error is the spatial run's own.
  const Metrics m = gentle.metrics();
  EXPECT_NE(slurp(files.html).find(">" + std::string(fmtFixed(1000 * m.rms_error_m)) + "<"), std::string::npos);
  // Runs of the other dimension are refused, and nothing is written.
  const fs::path refused = freshDir("report_spatial_refused");
  Scenario planar = paper();
  planar.simulation.duration = 0.2;
  Simulation planar_sim(planar, std::make_unique<EePd>(planar.system, 400, 40));
  planar_sim.run();
  const SimulationResult planar_run = planar_sim.result();
  EXPECT_THROW(writeReport(refused.string(), sc, {{"planar", &planar_run}}), InputError);
  EXPECT_THROW(writeReport(refused.string(), planar, {{"spatial", nullptr, &gentle}}), InputError);
  EXPECT_FALSE(fs::exists(refused));
}

TEST(Report, ACellTooLongForItsColumnWrapsInsteadOfShrinkingOutOfSight) {
  // The 6-DoF NMPC's summary in the "Controllers" table is longer than its column: it
  // shrinks to 7 pt at the least (7/8 of the header's 8 pt), then wraps onto a second line
  // within the column.
  Scenario sc = loadScenario(std::string(SPACEARM_SOURCE_DIR) + "/resources/scenarios/spatial_square.json");
  sc.simulation.duration = 0.2;
  SpatialSimulation run(sc);
  run.run();
  const fs::path dir = freshDir("report_wrapped_cell");
  const ReportFiles files = writeReport(dir.string(), sc, {{"nmpc", nullptr, &run}});
  struct Word {
    double x0, y0, x1, y1;
    std::string text;
  };
  std::vector<Word> words;
  const std::string boxes = shell("pdftotext -bbox -enc UTF-8 '" + files.pdf + "' -").first;
  const std::regex word(R"re(<word xMin="([0-9.]+)" yMin="([0-9.]+)" xMax="([0-9.]+)" yMax="([0-9.]+)">([^<]*)</word>)re");
  for (std::sregex_iterator it(boxes.begin(), boxes.end(), word), end; it != end; ++it)
    words.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4]), (*it)[5]});
  std::size_t header = 0, first = 0;
  for (std::size_t i = 0; i + 1 < words.size() && !first; ++i) {
    if (words[i].text == "Controller") header = i;
    if (words[i].text == "NMPC:" && words[i + 1].text == "T") first = i;
  }
  ASSERT_GT(first, header) << boxes;
  const double header_height = words[header].y1 - words[header].y0;
  std::set<double> lines;
  std::size_t i = first;
  for (; i < words.size(); ++i) {
    const Word& w = words[i];
    EXPECT_GE(w.y1 - w.y0, 7.0 / 8.0 * header_height - 0.05) << w.text;
    EXPECT_LE(w.x1, words[header].x1 + 0.5) << w.text;  // within the table's right edge
    lines.insert(w.y0);
    if (w.text == "ms" && words[i - 1].text == "50.0") break;
  }
  ASSERT_LT(i, words.size()) << "the summary's end";
  EXPECT_EQ(lines.size(), 2u);
}

// ---------------------------------------------------------------------------------------
// The Monte Carlo study's report.

TEST(MonteCarloReport, PercentilesHistogramsAndCdfsOfEachController) {
  StudyGroup a, b;
  a.label = "nmpc";
  b.label = "msac:dynamic_inverse";
  for (StudyGroup* g : {&a, &b}) g->names = {"rms_error_mm", "corner_rms_error_mm", "max_abs_u1_Nm", "max_abs_u2_Nm", "max_torque_rate"};
  a.values = {{0.1, 0.2, 0.3, 0.4}, {0.2, 0.2, 0.2, 0.2}, {1, 5, 2, 2}, {3, 1, 4, 2}, {10, 20, 30, 40}};
  b.values = {{1, 2, 3, 4}, {1, 1, 1, 1}, {20, 21, 22, 24}, {1, 1, 1, 1}, {1e4, 1e4, 1e4, 1e4}};
  a.runs = b.runs = 4;
  b.failed = 1;
  const fs::path dir = freshDir("report_montecarlo");
  const ReportFiles files = writeMonteCarloReport(dir.string(), "square", "4 runs per controller.", {a, b});
  EXPECT_EQ(files.pdf_pages, 1);
  const std::string html = slurp(dir / "report.html");
  // p50 / p95 / max, interpolated: rms of a {0.1 … 0.4}: 0.25, 0.385, 0.4; of b: 2.5, 3.85, 4;
  // the peak torque is the larger joint's per run, a: {3, 5, 4, 2}: 3.5, 4.85, 5.
  EXPECT_NE(html.find("0.250 / 0.385 / 0.400"), std::string::npos);
  EXPECT_NE(html.find("2.50 / 3.85 / 4.00"), std::string::npos);
  EXPECT_NE(html.find("3.50 / 4.85 / 5.00"), std::string::npos);
  EXPECT_NE(html.find("21.5 / 23.7 / 24.0"), std::string::npos);  // b: {20, 21, 22, 24}
  size_t cdfs = 0;
  for (size_t at = html.find("Cumulative distribution"); at != std::string::npos; at = html.find("Cumulative distribution", at + 1))
    ++cdfs;
  EXPECT_EQ(cdfs, 2u);  // rms error and peak torque
  EXPECT_NE(html.find("msac:dynamic_inverse"), std::string::npos);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 2);
  EXPECT_THROW(writeMonteCarloReport(dir.string(), "square", "", {}), InputError);
}
