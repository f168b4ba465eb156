#include <spacearm/spatial_simulation.hpp>
#include <spacearm/recorded_signals.hpp>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <chrono>
#include <cmath>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>

namespace spacearm {

using Clock = std::chrono::steady_clock;

namespace {
struct SpatialReferenceRegistry {
  std::mutex mutex;
  std::map<std::string, SpatialReferenceFactory> factories;
};
SpatialReferenceRegistry& spatialReferenceRegistry() {
  static SpatialReferenceRegistry registry;
  return registry;
}
}  // namespace

void registerSpatialReference(const std::string& type, SpatialReferenceFactory factory) {
  SpatialReferenceRegistry& r = spatialReferenceRegistry();
  std::lock_guard<std::mutex> lock(r.mutex);
  r.factories[type] = std::move(factory);
}

std::unique_ptr<SpatialReference> makeSpatialReference(const Scenario& s) {
  if (!s.spatial) throw InputError("system.dimension: a spatial reference needs a spatial scenario");
  const SpatialSystem& sys = *s.spatial;
  const ReferenceSpec& R = s.reference;
  const Vector3d ee0 = kinematics(sys, s.initial.q).ee;
  // The plane's orthonormal axes: the first direction, and the second's part orthogonal to it.
  const Vector3d e1 = R.first_axis.normalized();
  const Vector3d e2 = (R.second_axis - R.second_axis.dot(e1) * e1).normalized();
  std::shared_ptr<const Reference> planar;
  Vector3d centre = Vector3d::Zero();
  try {
    if (R.type == "square") {
      // In the plane's coordinates about the centre: the first corner at (−a/2, −a/2), the
      // first side along +first_axis, the second along +second_axis.
      const double half = R.side / 2;
      planar = makeSquare(Vector2d(-half, -half), R.side, R.side_duration, 0.0, true, R.hold);
      centre = R.centre ? *R.centre : Vector3d(ee0 + half * (e1 + e2));
    } else if (R.type == "circle") {
      // From (r, 0), its centre in direction 180° (the origin), counter-clockwise.
      planar = std::make_shared<CircleReference>(Vector2d(R.radius, 0), R.radius, 180.0, R.period, true, R.hold);
      centre = R.centre ? *R.centre : Vector3d(ee0 - R.radius * e1);
    } else if (R.type == "polyline") {
      std::vector<Vector3d> points{ee0};
      points.insert(points.end(), R.spatial_waypoints.begin(), R.spatial_waypoints.end());
      std::vector<double> d = R.segment_durations;
      if (d.empty())
        for (size_t i = 1; i < points.size(); ++i) d.push_back(std::max(0.1, (points[i] - points[i - 1]).norm() / R.speed));
      return SpatialReference::polyline(std::move(points), std::move(d), R.time_law, R.hold);
    } else if (R.type == "joint") {
      planar = std::make_shared<JointReference>(s.initial.q.tail(sys.joints()), R.target_joints, R.duration, R.time_law,
                                                R.hold);
    } else {
      SpatialReferenceFactory factory;
      {
        SpatialReferenceRegistry& r = spatialReferenceRegistry();
        std::lock_guard<std::mutex> lock(r.mutex);
        const auto it = r.factories.find(R.type);
        if (it != r.factories.end()) factory = it->second;
      }
      if (factory) return factory(s);
      if (R.type == "planned")
        throw InputError("reference.type: \"planned\" needs the optimal planner, which this program does not serve "
                         "(link spacearm::planner and call registerPlanner())");
      throw InputError("reference.type: \"" + R.type +
                       "\" is not available for spatial scenarios yet: expected \"square\", \"circle\", \"polyline\", "
                       "\"joint\" or \"planned\"");
    }
    return std::make_unique<SpatialReference>(planar, centre, e1, e2);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("reference: ") + e.what());
  }
}

SpatialSimulation::SpatialSimulation(const Scenario& s)
    : SpatialSimulation(s, s.spatial ? makeSpatialController(s) : nullptr) {}

SpatialSimulation::SpatialSimulation(const Scenario& s, std::unique_ptr<SpatialController> controller)
    : scenario_(s),
      controller_(std::move(controller)),
      plant_(s.spatial ? s.spatialPlant() : SpatialSystem{}) {
  if (!scenario_.spatial) throw InputError("system.dimension: a spatial simulation needs a spatial scenario");
  checkControllerTiming(scenario_);
  init();
}

SpatialSimulation::~SpatialSimulation() = default;

void SpatialSimulation::init() {
  const SimulationSpec& sim = scenario_.simulation;
  const DisturbanceSpec& D = scenario_.disturbances;
  reference_ = makeSpatialReference(scenario_);
  corners_ = detail::cornerTimes(reference_->keyTimes(), reference_->duration() - scenario_.reference.hold);
  x_ = scenario_.initial;
  t_ = 0;
  k_ = 0;
  const detail::LoopTiming timing = detail::loopTiming(sim, controller_->period(), controller_->name(), warnings_);
  period_ = timing.period;
  substeps_ = timing.substeps;
  delay_ = timing.delay;
  total_steps_ = timing.total_steps;
  actuators_.reset(scenario_.spatial->joints(), timing.delay_steps);
  samples_.clear();
  samples_.reserve(total_steps_);
  rng_.seed(D.seed);
  fault_.clear();
  controller_->reset();
}

State SpatialSimulation::measuredState() {
  const VectorXd& sigma = scenario_.disturbances.measurement_noise_std;
  if (!sigma.size()) return x_;
  const int nv = scenario_.spatial->dofs(), n = scenario_.spatial->joints();
  VectorXd noise(2 * nv);
  for (int i = 0; i < 2 * nv; ++i) noise[i] = std::normal_distribution<double>(0.0, sigma[i])(rng_);
  State m = x_;
  m.q.head<3>() += noise.head<3>();
  // The attitude turned by the noise's rotation vector, in the satellite frame.
  const Eigen::Vector3d turn = noise.segment<3>(3);
  const Eigen::Quaterniond attitude(x_.q[3], x_.q[4], x_.q[5], x_.q[6]);
  const double angle = turn.norm();
  const Eigen::Quaterniond noisy =
      angle > 0 ? attitude * Eigen::Quaterniond(Eigen::AngleAxisd(angle, turn / angle)) : attitude;
  m.q.segment<4>(3) << noisy.w(), noisy.x(), noisy.y(), noisy.z();
  m.q.tail(n) += noise.segment(6, n);
  m.v += noise.tail(nv);
  return m;
}

bool SpatialSimulation::finished() const { return k_ >= total_steps_ || !fault_.empty(); }

const SpatialSample& SpatialSimulation::step() {
  const auto wall0 = Clock::now();
  const SpatialSystem& sys = scenario_.spatialPlant();  // where the arm really is
  const DisturbanceSpec& dist = scenario_.disturbances;
  const int n = sys.joints();

  const std::vector<SpatialReferencePoint> preview =
      reference_->preview(t_, period_, std::max(1, controller_->previewCount()));
  const State measured = measuredState();
  SpatialControlInput in;
  in.t = t_;
  in.state = &measured;
  in.preview = &preview;
  in.control_period = period_;
  in.delay = delay_;
  in.reference = reference_.get();
  const auto c0 = Clock::now();
  ControlOutput out = controller_->compute(in);
  const double ctrl_ms = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();

  SpatialSample smp;
  smp.t = t_;
  smp.x = x_;
  smp.ee = kinematics(sys, x_.q).ee;
  smp.ee_vel = endEffectorVelocity(sys, x_.q, x_.v).head<3>();
  smp.has_ee_ref = preview[0].has_ee;
  smp.ee_ref = preview[0].has_ee ? preview[0].p : Vector3d::Constant(NAN);
  smp.momentum = momentum(sys, x_.q, x_.v);
  detail::takeOutput(smp, out, ctrl_ms);
  smp.predicted_ee = std::move(out.predicted_ee_3d);
  const long first_step = static_cast<long>(k_) * substeps_;
  actuators_.command(first_step, detail::Actuators::checked(out, n, sys.torque_limit, smp.status, smp.message));

  const double h = period_ / substeps_;
  VectorXd u_plant;
  for (int s = 0; s < substeps_; ++s) {
    const double ts = t_ + s * h;
    const VectorXd& actuator = actuators_.at(first_step + s, h, dist.torque_rate_limit);
    if (s == 0) smp.u = actuator;
    u_plant = actuator;
    if (dist.torque_noise_std.size())
      for (int i = 0; i < n; ++i) u_plant[i] += std::normal_distribution<double>(0.0, dist.torque_noise_std[i])(rng_);
    const SpatialReferencePoint r = reference_->at(ts);
    if (r.has_ee) detail::addError(smp, (kinematics(sys, x_.q).ee - r.p).norm(), ts, corners_, scenario_.simulation.corner_window);
    SpatialWrench w;
    for (const Impulse& im : dist.impulses)
      if (ts >= im.t - 1e-12 && ts < im.t + im.duration - 1e-12) {
        w.force += im.force;
        w.torque += im.torque;
      }
    before_step_ = x_;
    spatialRk4Step(plant_, x_.q, x_.v, u_plant, h, w);
    if (!detail::keepFinite(x_, before_step_, sys, u_plant, ts, smp, fault_)) break;
  }
  ++k_;
  t_ = k_ * period_;
  samples_.push_back(std::move(smp));
  wall_s_ += std::chrono::duration<double>(Clock::now() - wall0).count();
  return samples_.back();
}

void SpatialSimulation::run(const std::atomic<bool>* cancel, const std::function<void(const SpatialSample&)>& on_sample) {
  while (!finished()) {
    if (cancel && cancel->load(std::memory_order_relaxed)) break;
    const SpatialSample& s = step();
    if (on_sample) on_sample(s);
  }
}

Metrics SpatialSimulation::metrics() const {
  Metrics m;
  const SpatialSystem& sys = scenario_.spatialPlant();
  m.control_period_s = period_;
  m.corner_window_s = scenario_.simulation.corner_window;
  m.corner_times_s = corners_;
  m.delay_s = delay_;
  m.steps = static_cast<int>(samples_.size());
  m.completed = k_ >= total_steps_ && fault_.empty();
  m.fault = fault_;
  m.max_abs_torque_Nm = VectorXd::Zero(sys.joints());
  if (samples_.empty()) return m;
  detail::addSampleMetrics(m, samples_, period_, wall_s_, t_);
  const SpatialMomentum p0 = samples_.front().momentum;
  const Vector3d c0 = centreOfMass(sys, samples_.front().x.q);
  auto drifts = [&](const VectorXd& q, const SpatialMomentum& p) {
    m.linear_momentum_drift = std::max(m.linear_momentum_drift, (p.linear - p0.linear).norm());
    m.angular_momentum_drift = std::max(m.angular_momentum_drift, (p.angular - p0.angular).norm());
    m.com_drift_m = std::max(m.com_drift_m, (centreOfMass(sys, q) - c0).norm());
  };
  for (const SpatialSample& s : samples_) {
    drifts(s.x.q, s.momentum);
    // σ_min of J*'s translational rows, as for the planar system.
    const MatrixXd J = dynamicJacobian(*scenario_.spatial, s.x.q).topRows(3);  // the model's, as the planar metric
    m.min_dynamic_singular_value =
        std::min(m.min_dynamic_singular_value, Eigen::JacobiSVD<MatrixXd>(J).singularValues().minCoeff());
  }
  drifts(x_.q, momentum(sys, x_.q, x_.v));
  const VectorXd& q0 = scenario_.initial.q;
  m.base_drift_position = x_.q.head<3>() - q0.head<3>();
  const Eigen::Quaterniond a0(q0[3], q0[4], q0[5], q0[6]), a1(x_.q[3], x_.q[4], x_.q[5], x_.q[6]);
  m.base_drift_attitude = a0.angularDistance(a1);
  return m;
}

std::string spatialStateCsvColumns(int joints) {
  std::string s = "t,x,y,z,qw,qx,qy,qz";
  for (int i = 1; i <= joints; ++i) s += ",q" + std::to_string(i);
  s += ",vx,vy,vz,wx,wy,wz";
  for (int i = 1; i <= joints; ++i) s += ",dq" + std::to_string(i);
  return s;
}

Sample planeView(const SpatialSample& s, const SpatialReference& plane) {
  Sample out;
  out.t = s.t;
  out.x = s.x;
  const Vector3d ee = plane.planeCoordinates(s.ee);
  out.ee = ee.head<2>();
  out.has_ee_ref = s.has_ee_ref;
  if (s.has_ee_ref) {
    const Vector3d ref = plane.planeCoordinates(s.ee_ref);
    out.ee_ref = ref.head<2>();
    out.ee_off_plane = ee.z() - ref.z();
  }
  const Vector3d e1 = plane.axis(0), e2 = plane.axis(1);
  out.ee_vel = Vector2d(e1.dot(s.ee_vel), e2.dot(s.ee_vel));
  out.u = s.u;
  out.momentum.linear = Vector2d(e1.dot(s.momentum.linear), e2.dot(s.momentum.linear));
  out.momentum.angular = e1.cross(e2).dot(s.momentum.angular);
  out.status = s.status;
  out.message = s.message;
  out.iterations = s.iterations;
  out.cost = s.cost;
  out.ctrl_ms = s.ctrl_ms;
  out.prep_ms = s.prep_ms;
  out.feedback_ms = s.feedback_ms;
  out.extras = s.extras;
  out.predicted_ee.reserve(s.predicted_ee.size());
  for (const Vector3d& p : s.predicted_ee) out.predicted_ee.push_back(plane.planeCoordinates(p).head<2>());
  out.error_sq_sum = s.error_sq_sum;
  out.error_max = s.error_max;
  out.error_count = s.error_count;
  out.corner_sq_sum = s.corner_sq_sum;
  out.corner_max = s.corner_max;
  out.late_sq_sum = s.late_sq_sum;
  out.late_max = s.late_max;
  out.corner_count = s.corner_count;
  out.late_count = s.late_count;
  return out;
}

std::string spatialTimeseriesCsv(const SpatialSimulation& sim) {
  return signalsCsv(recordedSpatialSignals(sim.scenario().spatial->joints(), sim.controller().extraNames()),
                    sim.samples());
}

void writeSpatialResults(const std::string& dir, const SpatialSimulation& sim) {
  detail::writeRunFiles(dir, spatialTimeseriesCsv(sim), sim.metrics().json(), scenarioToJson(sim.scenario()));
}

}  // namespace spacearm
