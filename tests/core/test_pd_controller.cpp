// The PD controller type, registered with its own parameters from one file: read, written,
// swept like the core's own, and its law the MSAC's with every adaptation rate zero.
#include <spacearm/controller.hpp>
#include <spacearm/parameters.hpp>
#include <spacearm/scenario.hpp>
#include <spacearm/simulation.hpp>
#include <spacearm/study.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_support.hpp"

using namespace spacearm;

namespace {

Scenario pdScenario(double kp, double kd) {
  Scenario s = paperScenario();
  s.controller.type = "pd";
  s.controller.settings["controller.pd.kp"] = kp;
  s.controller.settings["controller.pd.kd"] = kd;
  s.simulation.duration = 6.0;
  return s;
}

}  // namespace

TEST(PdController, ItsSectionIsReadWrittenAndRangeChecked) {
  const std::vector<std::string> types = registeredControllers();
  EXPECT_NE(std::find(types.begin(), types.end(), "pd"), types.end());
  const Scenario s = pdScenario(900, 60);
  const std::string json = scenarioToJson(s);
  EXPECT_NE(json.find("\"pd\""), std::string::npos) << json;
  const Scenario back = parseScenario(json);
  EXPECT_EQ(back.controller.type, "pd");
  EXPECT_EQ(findParameter(back, "controller.pd.kp")->get(back), 900);
  EXPECT_EQ(findParameter(back, "controller.pd.kd")->get(back), 60);
  EXPECT_EQ(scenarioToJson(back), json);
  // Defaults where the file says nothing; --set reaches the keys; bad values name the key.
  nlohmann::json bare = nlohmann::json::parse(json);
  bare["controller"] = {{"type", "pd"}};
  const Scenario defaults = parseScenario(bare.dump());
  EXPECT_EQ(findParameter(defaults, "controller.pd.period")->get(defaults), 0.002);
  const Scenario set = parseScenario(json, ".", {"controller.pd.kd=12.5"});
  EXPECT_EQ(findParameter(set, "controller.pd.kd")->get(set), 12.5);
  for (const char* bad : {"controller.pd.kp=-1", "controller.pd.period=0", "controller.pd.ki=3"}) {
    try {
      parseScenario(json, ".", {bad});
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      const std::string key = std::string(bad).substr(0, std::string(bad).find('='));
      EXPECT_NE(std::string(e.what()).find(key.substr(key.rfind('.') + 1)), std::string::npos) << e.what();
    }
  }
  // Its keys are unknown under another controller type.
  EXPECT_THROW(parseScenario(scenarioToJson(paperScenario()), ".", {"controller.pd.kp=3"}), InputError);
  // And a comparison takes it like the others.
  EXPECT_EQ(parseControllerList("nmpc,pd").at(1).type, "pd");
}

TEST(PdController, IsMsacWithTheTransposedGeneralizedJacobianAndNoAdaptation) {
  // Independent of the PD's own code: MSAC's law with Γ = 0 is u = J*ᵀ (K_p0 e_p + K_d0 e_v).
  Scenario msac = paperScenario();
  msac.simulation.duration = 6.0;
  msac.controller.type = "msac";
  msac.controller.msac.jacobian = "dynamic_transpose";
  MsacGains& g = msac.controller.msac.gains;
  g.kp0 = 900;
  g.kd0 = 60;
  g.gamma_pp = g.gamma_pi = g.gamma_dp = g.gamma_di = 0;
  Simulation a(msac), b(pdScenario(900, 60));
  a.run();
  b.run();
  const SimulationResult ra = a.result(), rb = b.result();
  const std::vector<Sample>&sa = ra.samples(), &sb = rb.samples();
  ASSERT_EQ(sa.size(), sb.size());
  double worst = 0;
  for (size_t k = 0; k < sa.size(); ++k) worst = std::max(worst, (sa[k].u - sb[k].u).cwiseAbs().maxCoeff());
  EXPECT_LT(worst, 1e-9);
  EXPECT_EQ(rb.metrics().control_period_s, 0.002);
  EXPECT_LT(rb.metrics().rms_error_m, 0.01);  // it tracks the square
  EXPECT_EQ(controllerDisplayName(rb.scenario().controller), "PD J*ᵀ");
}
