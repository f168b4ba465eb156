#pragma once
/// The controller interface: called at each control instant with the time, the measured
/// state and a preview of the reference; returns the torque and diagnostics.
#include <spacearm/model.hpp>
#include <spacearm/reference.hpp>
#include <spacearm/spatial_reference.hpp>

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace spacearm {

struct Scenario;

struct ControlInput {
  double t = 0;
  const State* state = nullptr;
  /// Reference at t + k·control_period, k = 0..preview_count-1 (k = 0 is now).
  const std::vector<ReferencePoint>* preview = nullptr;
  double control_period = 0.05;
  /// The whole reference, for controllers that sample it on their own grid (NMPC).
  const Reference* reference = nullptr;
  /// The actuation delay [s]: this call's torque acts from t + delay; until then the
  /// earlier ones do (zero before the first).
  double delay = 0;
};

/// Solver outcome as a value (never a print).
enum class ControlStatus { Ok, IterationLimit, TimeLimit, SolverFailure, NonFinite };
std::string toString(ControlStatus s);

struct ControlOutput {
  VectorXd torque;  ///< n, before saturation
  ControlStatus status = ControlStatus::Ok;
  std::string message;      ///< detail, e.g. Ipopt's status name
  int iterations = 0;
  double cost = 0;
  double wall_ms = 0;       ///< filled in by the simulator
  /// The two phases of a real-time iteration [ms]: preparation (linearise, condense and
  /// factorise, before the state is known) and feedback (embed the state, solve the QP).
  /// Zero for controllers without the split.
  double prep_ms = 0, feedback_ms = 0;
  /// Predicted end-effector path over the horizon (NMPC), empty otherwise; a spatial
  /// controller's in the world frame in predicted_ee_3d.
  std::vector<Vector2d> predicted_ee;
  std::vector<Eigen::Vector3d> predicted_ee_3d;
  /// Scalars a controller wants recorded (e.g. adaptive gains), named by extraNames().
  std::vector<double> extras;
};

/// The same for a spatial system: the state as in spatial.hpp, the reference in 3-D.
struct SpatialControlInput {
  double t = 0;
  const State* state = nullptr;  ///< q = [x, y, z, qw, qx, qy, qz, θ…], v = [v, ω_body, θ̇…]
  const std::vector<SpatialReferencePoint>* preview = nullptr;
  double control_period = 0.05;
  const SpatialReference* reference = nullptr;
  double delay = 0;
};

/// A controller of a planar (ControlInput) or spatial (SpatialControlInput) system.
template <class Input>
class ControllerFor {
 public:
  virtual ~ControllerFor() = default;
  virtual std::string name() const = 0;
  /// The controller's own update period [s], or 0 for the scenario's control period.
  virtual double period() const { return 0.0; }
  /// How many preview points (spaced by the control period) the controller wants.
  virtual int previewCount() const { return 1; }
  virtual ControlOutput compute(const Input& in) = 0;
  /// Forget all internal state (warm starts, adaptive gains).
  virtual void reset() {}
  /// Names of the extras this controller reports, for table headers.
  virtual std::vector<std::string> extraNames() const { return {}; }
};
using Controller = ControllerFor<ControlInput>;
using SpatialController = ControllerFor<SpatialControlInput>;

/// Builds a controller from the scenario's controller section, with the scenario's
/// system as its model. Throws InputError for bad parameters.
using ControllerFactory = std::function<std::unique_ptr<Controller>(const Scenario&)>;
/// The same for a spatial scenario (system.dimension "spatial"), with its system as the model.
using SpatialControllerFactory = std::function<std::unique_ptr<SpatialController>(const Scenario&)>;

class ParameterDeclarer;
/// A controller type as it registers: its name in the file, its factory and its own section
/// of the scenario's parameters (declared under "controller."; each applies only to a
/// scenario of this type). With that, the file's reader and writer, --set, sweeps, tune,
/// the studio's editor, the report and docs/scenario.md know the controller.
struct ControllerType {
  std::string type;   ///< controller.type in the file, e.g. "pd"
  std::string label;  ///< for a person, e.g. "PD (J_Mᵀ)"
  std::string doc;    ///< one line for controller.type's documentation
  ControllerFactory factory;
  std::function<void(ParameterDeclarer&)> parameters;
  /// The type's spatial form; empty: the type runs planar scenarios only.
  SpatialControllerFactory spatial_factory = {};
};
/// Registers (or replaces) a controller type. Register before reading scenarios of it.
void registerController(ControllerType type);
std::unique_ptr<Controller> makeController(const Scenario& s);
/// The controller of a spatial scenario. Throws InputError for a type with no spatial form.
std::unique_ptr<SpatialController> makeSpatialController(const Scenario& s);
/// The registered types, the core's first, in the order they registered.
std::vector<ControllerType> registeredControllerTypes();
std::vector<std::string> registeredControllers();
/// Changes whenever a type registers: the parameter schema is rebuilt then.
int controllerRegistryGeneration();

struct ControllerSpec;
/// What a person calls a controller, the same in the studio and the reports, with the
/// paper's symbols for the Jacobians (J_M, J_Dyn; eq. 20):
/// "NMPC" (with the solver when it is not Ipopt: "NMPC RTI"), "MSAC J_Mᵀ", "MSAC J_Dyn⁻¹", …
std::string controllerDisplayName(const ControllerSpec& c);
/// "RTI", "SQP", "Ipopt".
std::string solverMethodName(const std::string& method);

/// Torques from a CSV file `t,u1,…,un`, zero-order hold (validation runs), for a planar
/// (OpenLoopController) or a spatial (SpatialOpenLoopController) system.
template <class Input>
class OpenLoopFor : public ControllerFor<Input> {
 public:
  OpenLoopFor(std::vector<double> times, std::vector<VectorXd> torques);
  static std::unique_ptr<OpenLoopFor> fromCsv(const std::string& path, int joints);  ///< throws InputError
  std::string name() const override { return "open_loop"; }
  ControlOutput compute(const Input& in) override;

 private:
  std::vector<double> times_;
  std::vector<VectorXd> torques_;
};
using OpenLoopController = OpenLoopFor<ControlInput>;
using SpatialOpenLoopController = OpenLoopFor<SpatialControlInput>;
extern template class OpenLoopFor<ControlInput>;
extern template class OpenLoopFor<SpatialControlInput>;

}  // namespace spacearm
