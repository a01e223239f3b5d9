#include "rhid/model/model.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <mutex>
#include <set>
#include <Eigen/Eigenvalues>
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include "rhid/common/error.hpp"
#include "rhid/common/json_reader.hpp"
#include "rhid/common/limits.hpp"
#include "rhid/model/urdf_file.hpp"

namespace rhid {

namespace {


Pose toPose(const urdf::Pose& p) {
  Pose out;
  out.R = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  out.p = Vec3(p.position.x, p.position.y, p.position.z);
  return out;
}

bool isMovable(const urdf::Joint& j) {
  return j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS || j.type == urdf::Joint::PRISMATIC;
}

// Rigid transform of a movable joint at a frozen position.
Pose jointMotion(const urdf::Joint& j, double q) {
  const Vec3 axis = Vec3(j.axis.x, j.axis.y, j.axis.z).normalized();
  Pose m;
  if (j.type == urdf::Joint::PRISMATIC) {
    m.p = axis * q;
  } else if (j.type == urdf::Joint::REVOLUTE || j.type == urdf::Joint::CONTINUOUS) {
    m.R = Eigen::AngleAxisd(q, axis).toRotationMatrix();
  }
  return m;
}

// Adds a rigid inertia (given in a frame at `pose` within the body) to a body's lumped inertia.
void addInertia(LinkInertial& body, const LinkInertial& part, const Pose& pose) {
  if (part.mass <= 0.0) return;
  const Vec3 c_part = pose.act(part.com);
  const Mat3 I_part = pose.R * part.inertia * pose.R.transpose();
  const double m = body.mass + part.mass;
  const Vec3 c = (body.mass * body.com + part.mass * c_part) / m;
  auto shift = [](double mass, const Vec3& r) {  // parallel-axis term m (|r|^2 I - r r^T)
    return Mat3(mass * (r.squaredNorm() * Mat3::Identity() - r * r.transpose()));
  };
  body.inertia = body.inertia + shift(body.mass, body.com - c) + I_part + shift(part.mass, c_part - c);
  body.com = c;
  body.mass = m;
}

// What is wrong with a link's collision primitives, or "": sizes finite, at least 1e-6 m and
// at most 100 m (the plant builds Bullet shapes of them; other geometry is the plant's to refuse).
std::string collisionProblem(const urdf::Link& link) {
  const auto bad = [](double v) { return !(std::isfinite(v) && v >= 1e-6 && v <= 100.0); };
  for (const auto& c : link.collision_array) {
    if (!c || !c->geometry) continue;
    const urdf::Geometry& g = *c->geometry;
    if (g.type == urdf::Geometry::BOX) {
      const auto& d = static_cast<const urdf::Box&>(g).dim;
      if (bad(d.x) || bad(d.y) || bad(d.z)) return "a <box> size";
    } else if (g.type == urdf::Geometry::CYLINDER) {
      const auto& cy = static_cast<const urdf::Cylinder&>(g);
      if (bad(cy.radius) || bad(cy.length)) return "a <cylinder> radius and length";
    } else if (g.type == urdf::Geometry::SPHERE) {
      if (bad(static_cast<const urdf::Sphere&>(g).radius)) return "a <sphere> radius";
    }
  }
  return {};
}

LinkInertial urdfInertial(const urdf::Link& link) {
  LinkInertial in;
  if (!link.inertial) return in;
  const auto& u = *link.inertial;
  const Pose origin = toPose(u.origin);
  Mat3 I;
  I << u.ixx, u.ixy, u.ixz, u.ixy, u.iyy, u.iyz, u.ixz, u.iyz, u.izz;
  in.mass = u.mass;
  in.com = origin.p;
  in.inertia = origin.R * I * origin.R.transpose();
  return in;
}

}  // namespace

int Model::frameIndex(const std::string& frame_name) const {
  for (std::size_t i = 0; i < frames.size(); ++i)
    if (frames[i].name == frame_name) return static_cast<int>(i);
  std::string known;
  for (std::size_t i = 0; i < frames.size(); ++i) known += (i ? ", " : "") + frames[i].name;
  throw Error(urdf_file.string() + ": no link named \"" + frame_name + "\" in robot \"" + name +
              "\" (links: " + known + ")");
}

bool Model::hasFrame(const std::string& frame_name) const {
  for (const auto& f : frames)
    if (f.name == frame_name) return true;
  return false;
}

int Model::coordinateIndex(const std::string& joint_name) const {
  for (int i = 0; i < kNv; ++i)
    if (bodies[i].joint_name == joint_name) return i;
  std::string known;
  for (int i = 0; i < kNv; ++i) known += (i ? ", " : "") + bodies[i].joint_name;
  throw Error(urdf_file.string() + ": no coordinate named \"" + joint_name + "\" (coordinates: " + known + ")");
}

double Model::totalMass() const {
  double m = 0.0;
  for (const auto& b : bodies) m += b.inertial.mass;
  return m;
}

namespace {

// urdfdom reports what it cannot parse through console_bridge and, for some elements, goes on
// without them: an <inertial> with mass="nan" is logged and the link kept without its mass.
// While the parser runs, its errors are collected here (not printed) and turned into the
// loader's one error; its warnings and lower still reach the previous handler. console_bridge
// drops messages below its level before any handler sees them, so the level is at most ERROR
// while the parser runs. The previous handler and level are put back by value, into both of
// console_bridge's slots (its current and its "previous" handler): its own restore swaps the
// two, which would leave this object, once destroyed, in the "previous" one.
class UrdfParserLog : public console_bridge::OutputHandler {
 public:
  UrdfParserLog() : previous_(console_bridge::getOutputHandler()), level_(console_bridge::getLogLevel()) {
    console_bridge::useOutputHandler(this);
    if (level_ > console_bridge::CONSOLE_BRIDGE_LOG_ERROR) console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_ERROR);
  }
  ~UrdfParserLog() override {
    console_bridge::setLogLevel(level_);
    console_bridge::useOutputHandler(previous_);
    console_bridge::useOutputHandler(previous_);
  }
  UrdfParserLog(const UrdfParserLog&) = delete;
  UrdfParserLog& operator=(const UrdfParserLog&) = delete;
  void log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) {
      if (!errors_.empty()) errors_ += "; ";
      errors_ += text;
    } else if (previous_ != nullptr) {
      previous_->log(text, level, filename, line);
    }
  }
  const std::string& errors() const { return errors_; }

 private:
  console_bridge::OutputHandler* previous_;
  console_bridge::LogLevel level_;
  std::string errors_;
};

// The handler is process-wide: one parse at a time.
std::mutex urdf_parser_mutex;

}  // namespace

urdf::ModelInterfaceSharedPtr parseUrdfFile(const std::string& file) {
  const std::lock_guard<std::mutex> lock(urdf_parser_mutex);
  UrdfParserLog log;
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(file);
  if (!log.errors().empty()) throw UrdfError(file + ": not a valid URDF: " + log.errors());
  if (!model) throw UrdfError(file + ": not a valid URDF (the parser gave no reason)");
  return model;
}

Model loadModel(const std::filesystem::path& urdf, const std::string& parameter_set, const std::string& tip_link) {
  if (!std::ifstream(urdf)) throw UrdfError(urdf.string() + ": cannot open robot description (does it exist?)");
  return loadModel(urdf, loadParameters(resolveParameterFile(urdf, parameter_set)), tip_link);
}

Model loadModel(const std::filesystem::path& urdf_path, const RobotParameters& parameters, const std::string& tip_link) {
  const std::string file = urdf_path.string();
  {
    std::ifstream probe(urdf_path);
    if (!probe) throw UrdfError(file + ": cannot open robot description (does it exist?)");
  }
  const urdf::ModelInterfaceSharedPtr urdf = parseUrdfFile(file);

  Model model;
  model.name = urdf->getName();
  model.urdf_file = urdf_path;
  model.parameters = parameters;
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  model.root_link = root->name;

  // Every override must name something that exists.
  for (const auto& [link, _] : parameters.links)
    if (!urdf->getLink(link))
      throw Error(parameters.source_file + ": /links/" + link + ": no link named \"" + link + "\" in " + file);
  if (parameters.payload && !urdf->getLink(parameters.payload->link))
    throw Error(parameters.source_file + ": /payload/link: no link named \"" + parameters.payload->link + "\" in " + file);

  // The arm: movable joints on the path root -> tip.
  const urdf::LinkConstSharedPtr tip = urdf->getLink(tip_link);
  if (!tip) throw UrdfError(file + ": no tip link named \"" + tip_link + "\"");
  std::vector<urdf::JointConstSharedPtr> chain;
  for (urdf::LinkConstSharedPtr l = tip; l->getParent(); l = l->getParent())
    if (isMovable(*l->parent_joint)) chain.insert(chain.begin(), l->parent_joint);
  if (static_cast<int>(chain.size()) != kNumArmDof)
    throw UrdfError(file + ": expected " + std::to_string(kNumArmDof) + " movable joints between \"" + root->name +
                "\" and \"" + tip_link + "\", found " + std::to_string(chain.size()));
  std::set<std::string> chain_names;
  for (const auto& j : chain) chain_names.insert(j->name);

  // Planar base: x, y (prismatic along world axes), yaw (revolute about world z).
  const char* base_names[kNumBaseDof] = {"base_x", "base_y", "base_yaw"};
  const Vec3 base_axes[kNumBaseDof] = {Vec3::UnitX(), Vec3::UnitY(), Vec3::UnitZ()};
  for (int i = 0; i < kNumBaseDof; ++i) {
    Body& b = model.bodies[i];
    b.joint_name = base_names[i];
    b.link_name = i == 2 ? root->name : std::string(base_names[i]);
    b.parent = i - 1;
    b.type = i == 2 ? JointType::kRevolute : JointType::kPrismatic;
    b.axis = base_axes[i];
  }

  double finger_upper = std::numeric_limits<double>::infinity();  // the smallest finger travel
  // Walk the tree, lumping fixed and frozen links into the body that carries them.
  std::function<void(const urdf::LinkConstSharedPtr&, int, const Pose&)> visit =
      [&](const urdf::LinkConstSharedPtr& link, int body, const Pose& link_in_body) {
        model.frames.push_back({link->name, body, link_in_body});
        LinkInertial inertial = urdfInertial(*link);
        // urdfdom checks no ranges.
        if (!std::isfinite(inertial.mass) || inertial.mass < 0.0 || inertial.mass > 1e3 ||
            !inertial.com.allFinite() || !inertial.inertia.allFinite() || inertial.inertia.cwiseAbs().maxCoeff() > 1e4)
          throw UrdfError(file + ": link \"" + link->name + "\": expected an <inertial> with a finite mass of at least 0 "
                      "and at most 1000 kg, a finite origin and finite inertia entries of at most 1e4 kg m^2");
        {
          // A physical inertia is positive semi-definite and obeys the triangle inequality
          // (rounding allowed for); the parameter files ask the same, with a positive minimum.
          const Vec3 ev = Eigen::SelfAdjointEigenSolver<Mat3>(inertial.inertia, Eigen::EigenvaluesOnly).eigenvalues();
          const double scale = ev.cwiseAbs().maxCoeff();
          if (ev[0] < -1e-9 * scale || ev[0] + ev[1] < ev[2] * (1.0 - 1e-6) || inertial.com.norm() > 10.0)
            throw UrdfError(file + ": link \"" + link->name + "\": expected an <inertial> whose inertia is positive "
                        "semi-definite and obeys the triangle inequality, with its origin within 10 m of the link");
        }
        if (const std::string what = collisionProblem(*link); !what.empty())
          throw UrdfError(file + ": link \"" + link->name + "\": expected " + what +
                      " of at least 1e-6 and at most 100 m in its <collision>");
        if (auto it = parameters.links.find(link->name); it != parameters.links.end()) inertial = it->second;
        addInertia(model.bodies[body].inertial, inertial, link_in_body);
        if (parameters.payload && parameters.payload->link == link->name)
          addInertia(model.bodies[body].inertial, parameters.payload->inertial, link_in_body);
        for (const auto& joint : link->child_joints) {
          const urdf::LinkConstSharedPtr child = urdf->getLink(joint->child_link_name);
          const Pose joint_origin = toPose(joint->parent_to_joint_origin_transform);
          if (!joint_origin.p.allFinite() || joint_origin.p.norm() > 100.0 || !joint_origin.R.allFinite())
            throw UrdfError(file + ": joint \"" + joint->name + "\": expected an <origin> within 100 m of its parent link");
          const Vec3 axis(joint->axis.x, joint->axis.y, joint->axis.z);
          if (joint->type != urdf::Joint::FIXED && !(axis.allFinite() && axis.norm() > 1e-6))
            throw UrdfError(file + ": joint \"" + joint->name + "\": expected an <axis> of non-zero length");
          if (joint->limits && joint->type != urdf::Joint::FIXED &&
              !(std::abs(joint->limits->lower) <= 1e3 && std::abs(joint->limits->upper) <= 1e3 &&
                joint->limits->effort <= 1e6 && joint->limits->velocity <= 1e6))
            throw UrdfError(file + ": joint \"" + joint->name + "\": expected <limit> lower and upper within +-1000 "
                        "and effort and velocity of at most 1e6");
          const Pose origin = link_in_body * joint_origin;
          if (chain_names.count(joint->name)) {
            int index = kNumBaseDof;
            while (chain[index - kNumBaseDof]->name != joint->name) ++index;
            Body& b = model.bodies[index];
            b.joint_name = joint->name;
            b.link_name = child->name;
            b.parent = body;
            b.placement = origin;
            b.type = joint->type == urdf::Joint::PRISMATIC ? JointType::kPrismatic : JointType::kRevolute;
            b.axis = Vec3(joint->axis.x, joint->axis.y, joint->axis.z).normalized();
            JointLimits& lim = model.limits[index];
            if (joint->type != urdf::Joint::CONTINUOUS && joint->limits) {
              lim.lower = joint->limits->lower;
              lim.upper = joint->limits->upper;
            }
            if (!joint->limits || !(joint->limits->effort > 0.0) || !(joint->limits->velocity > 0.0) ||
                !std::isfinite(joint->limits->effort) || !std::isfinite(joint->limits->velocity))
              throw UrdfError(file + ": joint \"" + joint->name + "\": expected <limit> with a finite effort > 0 and a finite velocity > 0");
            if (joint->type != urdf::Joint::CONTINUOUS &&
                !(std::isfinite(lim.lower) && std::isfinite(lim.upper) && lim.lower < lim.upper))
              throw UrdfError(file + ": joint \"" + joint->name + "\": expected <limit> with finite lower < upper");
            lim.effort = joint->limits->effort;
            lim.velocity = joint->limits->velocity;
            visit(child, index, Pose::identity());
          } else {
            double q_frozen = 0.0;
            if (joint->limits && (joint->type == urdf::Joint::REVOLUTE || joint->type == urdf::Joint::PRISMATIC)) {
              if (!(std::isfinite(joint->limits->lower) && std::isfinite(joint->limits->upper) &&
                    joint->limits->lower <= joint->limits->upper))
                throw UrdfError(file + ": joint \"" + joint->name + "\": expected <limit> with finite lower <= upper");
              q_frozen = std::clamp(0.0, joint->limits->lower, joint->limits->upper);
            }
            if (joint->type == urdf::Joint::PRISMATIC && joint->limits)
              finger_upper = std::min(finger_upper, std::max(joint->limits->upper, 0.0));
            visit(child, body, origin * jointMotion(*joint, q_frozen));
          }
        }
      };
  visit(root, kNumBaseDof - 1, Pose::identity());
  // Both fingers open by the same amount (sim_world drives each to half the opening).
  model.gripper_max_opening = std::isfinite(finger_upper) ? 2.0 * finger_upper : 0.0;
  for (int i = 0; i < kNv; ++i)
    if (model.bodies[i].parent != i - 1) throw UrdfError(file + ": internal error: bodies are not a chain");

  // Mecanum base geometry from the four wheel joints.
  const char* wheels[kNumWheels] = {"wheel_joint_fl", "wheel_joint_fr", "wheel_joint_bl", "wheel_joint_br"};
  const double sx[kNumWheels] = {1, 1, -1, -1}, sy[kNumWheels] = {1, -1, 1, -1};
  for (int w = 0; w < kNumWheels; ++w) {
    const urdf::JointConstSharedPtr j = urdf->getJoint(wheels[w]);
    if (!j) throw UrdfError(file + ": expected a wheel joint named \"" + wheels[w] + "\" (mecanum base, eq. 80)");
    const Frame& f = model.frames[model.frameIndex(j->child_link_name)];
    if (f.body != kNumBaseDof - 1) throw UrdfError(file + ": wheel joint \"" + std::string(wheels[w]) + "\" is not on the base");
    const double l = f.placement.p.x() * sx[w], d = f.placement.p.y() * sy[w];
    const urdf::LinkConstSharedPtr wl = urdf->getLink(j->child_link_name);
    double r = 0.0;
    if (wl->collision && wl->collision->geometry && wl->collision->geometry->type == urdf::Geometry::CYLINDER)
      r = std::static_pointer_cast<urdf::Cylinder>(wl->collision->geometry)->radius;
    const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
    if (!positive(l) || !positive(d) || !positive(r) || !j->limits || !positive(j->limits->effort) ||
        !positive(j->limits->velocity))
      throw UrdfError(file + ": wheel \"" + std::string(wheels[w]) +
                  "\": expected it at (+-l, +-d) with a cylinder collision and <limit effort velocity>, both > 0 and finite");
    if (w == 0) {
      model.base = {r, l, d, j->limits->effort, j->limits->velocity};
    } else if (std::abs(l - model.base.half_length) > 1e-9 || std::abs(d - model.base.half_width) > 1e-9 ||
               std::abs(r - model.base.wheel_radius) > 1e-9) {
      throw UrdfError(file + ": wheel \"" + std::string(wheels[w]) + "\": the four wheels must be placed symmetrically with equal radii");
    }
  }
  // Generalized base limits implied by the wheels (pure motion along one coordinate).
  const BaseGeometry& bg = model.base;
  const double L = bg.half_length + bg.half_width;
  model.limits[0].velocity = model.limits[1].velocity = bg.wheel_velocity * bg.wheel_radius;
  model.limits[2].velocity = bg.wheel_velocity * bg.wheel_radius / L;
  model.limits[0].effort = model.limits[1].effort = kNumWheels * bg.wheel_effort / bg.wheel_radius;
  model.limits[2].effort = kNumWheels * bg.wheel_effort * L / bg.wheel_radius;

  // Friction and rotor inertia per coordinate.
  for (const auto& [joint, act] : parameters.joints) {
    int index = -1;
    for (int i = 0; i < kNv; ++i)
      if (model.bodies[i].joint_name == joint) index = i;
    if (index < 0)
      throw Error(parameters.source_file + ": /joints/" + joint + ": no coordinate named \"" + joint +
                  "\" (base_x, base_y, base_yaw or an arm joint of " + file + ")");
    model.actuation[index] = act;
    model.armature[index] = act.reflectedInertia();
  }
  return model;
}

Model loadModel(JsonObject& config, const std::string& urdf_key, const std::filesystem::path& urdf,
                const RobotParameters& parameters) {
  try {
    return loadModel(urdf, parameters);
  } catch (const UrdfError& e) {
    config.fail(urdf_key, std::string("a robot description the model loader accepts; ") + e.what());
  }
}

std::string startStateProblem(const Model& model, const VecN& q) {
  const auto num = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6g", v);
    return std::string(b);
  };
  for (int i = 0; i < 2; ++i)
    if (!(std::abs(q[i]) <= kMaxDistance))
      return std::string(i == 0 ? "the base's x" : "the base's y") + " is " + num(q[i]) + " m, more than " +
             num(kMaxDistance) + " m from the origin";
  if (!(std::abs(q[2]) <= kMaxAngle)) return "the base's yaw is " + num(q[2]) + " rad, more than one turn";
  for (int i = kNumBaseDof; i < kNv; ++i)
    if (!(q[i] >= model.limits[i].lower && q[i] <= model.limits[i].upper))
      return model.bodies[i].joint_name + " (q[" + std::to_string(i) + "]) is " + num(q[i]) +
             " rad, outside its limits [" + num(model.limits[i].lower) + ", " + num(model.limits[i].upper) + "]";
  return "";
}

}  // namespace rhid
