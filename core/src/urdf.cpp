#include <spacearm/scenario.hpp>
#include <spacearm/urdf.hpp>

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <mutex>
#include <vector>

namespace spacearm {

namespace {

Eigen::Matrix3d rotationOf(const urdf::Rotation& r) { return Eigen::Quaterniond(r.w, r.x, r.y, r.z).toRotationMatrix(); }
Vector3d vectorOf(const urdf::Vector3& v) { return Vector3d(v.x, v.y, v.z); }

/// The six entries [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] of a URDF inertial, turned by R (the
/// inertial frame in the target frame).
Vector6d inertiaEntries(const urdf::Inertial& in, const Eigen::Matrix3d& R) {
  Eigen::Matrix3d I;
  I << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  const Eigen::Matrix3d J = R * I * R.transpose();
  return (Vector6d() << J(0, 0), J(1, 1), J(2, 2), J(0, 1), J(0, 2), J(1, 2)).finished();
}

/// The parser's messages, kept for the error instead of printed (console_bridge's output
/// handler is global, so one parse at a time).
class KeepMessages : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN && first_.empty()) first_ = text;
  }
  const std::string& first() const { return first_; }

 private:
  std::string first_;
};

urdf::ModelInterfaceSharedPtr parse(const std::string& text) {
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  KeepMessages messages;
  console_bridge::useOutputHandler(&messages);
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(text);
  console_bridge::restorePreviousOutputHandler();
  if (!model)
    throw InputError("not a URDF robot description" + (messages.first().empty() ? "" : ": " + messages.first()));
  return model;
}

}  // namespace

UrdfArm urdfArm(const std::string& text, const std::string& base_link, const std::string& tip_link) {
  const urdf::ModelInterfaceSharedPtr model = parse(text);
  const urdf::LinkConstSharedPtr base = model->getLink(base_link), tip = model->getLink(tip_link);
  if (!base) throw InputError("base_link: no link \"" + base_link + "\" in the URDF");
  if (!tip) throw InputError("tip_link: no link \"" + tip_link + "\" in the URDF");
  // The chain, walked up from the tip.
  std::vector<urdf::JointConstSharedPtr> joints;
  for (urdf::LinkConstSharedPtr l = tip; l != base;) {
    if (!l->parent_joint)
      throw InputError("tip_link: \"" + tip_link + "\" is not below base_link \"" + base_link + "\" in the URDF");
    joints.push_back(l->parent_joint);
    l = model->getLink(l->parent_joint->parent_link_name);
  }
  std::reverse(joints.begin(), joints.end());
  if (joints.empty()) throw InputError("tip_link: the same link as base_link, so the arm has no joint");

  auto inertialOf = [&](const urdf::LinkConstSharedPtr& l) -> const urdf::Inertial& {
    if (!l->inertial || !(l->inertial->mass > 0))
      throw InputError("link \"" + l->name + "\": no <inertial> with a positive mass");
    return *l->inertial;
  };
  UrdfArm arm;
  SpatialSystem& sys = arm.system;
  // The satellite frame: the base link's axes, at its centre of mass.
  const urdf::Inertial& bi = inertialOf(base);
  sys.satellite.mass = bi.mass;
  sys.satellite.inertia = inertiaEntries(bi, rotationOf(bi.origin.rotation));
  const Vector3d base_com = vectorOf(bi.origin.position);

  // R: the current URDF link frame in the satellite's axes at zero joint angles.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  bool efforts = true;
  std::vector<double> effort;
  for (size_t i = 0; i < joints.size(); ++i) {
    const urdf::Joint& j = *joints[i];
    if (j.type != urdf::Joint::REVOLUTE && j.type != urdf::Joint::CONTINUOUS)
      throw InputError("joint \"" + j.name + "\": only revolute and continuous joints are supported");
    const urdf::Pose& T = j.parent_to_joint_origin_transform;
    SpatialLink link;
    // The joint's origin in the parent's frame (parallel to the satellite's at zero angles).
    link.joint_origin = R * vectorOf(T.position) - (i == 0 ? base_com : Vector3d::Zero());
    R = R * rotationOf(T.rotation);
    const Vector3d axis = vectorOf(j.axis);
    if (!(axis.norm() > 0)) throw InputError("joint \"" + j.name + "\": a zero axis");
    // URDF axes need not be unit; the model's must.
    link.joint_axis = R * axis.normalized();
    const urdf::Inertial& in = inertialOf(model->getLink(j.child_link_name));
    link.mass = in.mass;
    link.com = R * vectorOf(in.origin.position);
    link.inertia = inertiaEntries(in, R * rotationOf(in.origin.rotation));
    sys.links.push_back(link);
    efforts = efforts && j.limits && j.limits->effort > 0;
    effort.push_back(j.limits ? j.limits->effort : 0.0);
  }
  arm.tip_rotation = R;
  sys.ee = Vector3d::Zero();
  sys.torque_limit = Eigen::VectorXd::Constant(sys.joints(), 50.0);
  if (efforts) arm.effort_limits = Eigen::Map<const Eigen::VectorXd>(effort.data(), static_cast<Eigen::Index>(effort.size()));
  return arm;
}

}  // namespace spacearm
