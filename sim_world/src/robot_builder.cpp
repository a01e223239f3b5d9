// Builds a robot's btMultiBody from its URDF and parameter set.
//
// Link tree: a fixed, massless Bullet base at the world origin; link 0 prismatic along world x,
// link 1 prismatic along world y, then one Bullet link per rigid body: the URDF root
// (base_footprint, revolute about world z) and every link reached by an arm joint (revolute) or
// a finger joint (prismatic), each together with the links fixed to it (fixed joints, and the
// wheels, frozen). A body's inertia is the rigid sum of its members' own inertials (after the
// parameter overrides); its Bullet frame sits at the centre of mass along the principal axes
// (Bullet takes a diagonal inertia), and LinkInfo keeps where each URDF link frame is. A rotor
// link (isotropic inertia on the joint axis, carried by the joint's parent body) follows each
// arm joint that has rotor inertia.

#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <set>
#include <urdf_parser/urdf_parser.h>

#include "rhid/common/error.hpp"
#include "rhid/model/urdf_file.hpp"
#include "world_impl.hpp"

namespace rhid::sim::detail {

namespace {

Pose toPose(const urdf::Pose& p) {
  Pose out;
  out.R = Quat(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).normalized().toRotationMatrix();
  out.p = Vec3(p.position.x, p.position.y, p.position.z);
  return out;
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

// Rigid sum of two inertials given in the same frame (payloads).
LinkInertial combine(const LinkInertial& a, const LinkInertial& b) {
  if (b.mass <= 0.0) return a;
  if (a.mass <= 0.0) return b;
  LinkInertial out;
  out.mass = a.mass + b.mass;
  out.com = (a.mass * a.com + b.mass * b.com) / out.mass;
  auto shift = [](double m, const Vec3& r) { return Mat3(m * (r.squaredNorm() * Mat3::Identity() - r * r.transpose())); };
  out.inertia = a.inertia + shift(a.mass, a.com - out.com) + b.inertia + shift(b.mass, b.com - out.com);
  return out;
}

// Bullet link frame (CoM, principal axes) in the URDF link frame, and the principal moments.
struct PrincipalFrame {
  Pose frame;
  Vec3 moments = Vec3::Zero();
};

PrincipalFrame principalFrame(const LinkInertial& in) {
  PrincipalFrame pf;
  if (in.mass <= 0.0) return pf;
  Eigen::SelfAdjointEigenSolver<Mat3> eig(0.5 * (in.inertia + in.inertia.transpose()));
  Mat3 V = eig.eigenvectors();
  if (V.determinant() < 0.0) V.col(2) = -V.col(2);
  pf.frame.R = V;
  pf.frame.p = in.com;
  pf.moments = eig.eigenvalues();
  return pf;
}

std::unique_ptr<btConvexShape> makeShape(const urdf::Geometry& g, const std::string& where) {
  switch (g.type) {
    case urdf::Geometry::BOX: {
      const auto& b = static_cast<const urdf::Box&>(g);
      return std::make_unique<btBoxShape>(btVector3(b.dim.x / 2, b.dim.y / 2, b.dim.z / 2));
    }
    case urdf::Geometry::CYLINDER: {
      const auto& c = static_cast<const urdf::Cylinder&>(g);
      return std::make_unique<btCylinderShapeZ>(btVector3(c.radius, c.radius, c.length / 2));
    }
    case urdf::Geometry::SPHERE: {
      const auto& s = static_cast<const urdf::Sphere&>(g);
      return std::make_unique<btSphereShape>(s.radius);
    }
    default:
      throw Error(where + ": only box, cylinder and sphere collision primitives are supported by the plant");
  }
}

struct LinkDef {
  enum Type { kFixed, kRevolute, kPrismatic } type = kFixed;
  int parent = -1;
  double mass = 0.0;
  Vec3 moments = Vec3::Zero();
  btQuaternion rot_parent_to_this = btQuaternion::getIdentity();
  btVector3 axis{0, 0, 1};
  btVector3 parent_com_to_pivot{0, 0, 0};
  btVector3 pivot_to_com{0, 0, 0};
  const urdf::Link* urdf_link = nullptr;  // null for base_x, base_y and rotors
  bool on_arm = false;
};

}  // namespace

void buildRobot(Robot& robot, const RobotSpec& spec, const WorldConfig& config, btMultiBodyDynamicsWorld& world,
                int robot_index) {
  const std::string file = spec.urdf.string();
  robot.name = spec.name;
  robot.spec = spec;
  // The plant's model: validates the description, gives limits, base geometry, arm chain names.
  robot.model = std::make_unique<Model>(loadModel(spec.urdf, spec.parameters));
  robot.data = std::make_unique<Data>(*robot.model);
  const Model& model = *robot.model;
  const urdf::ModelInterfaceSharedPtr urdf = parseUrdfFile(file);

  std::set<std::string> arm_joints;
  for (int i = kNumBaseDof; i < kNv; ++i) arm_joints.insert(model.bodies[i].joint_name);

  auto inertialOf = [&](const urdf::Link& link) {
    LinkInertial in = urdfInertial(link);
    if (auto it = spec.parameters.links.find(link.name); it != spec.parameters.links.end()) in = it->second;
    if (spec.parameters.payload && spec.parameters.payload->link == link.name)
      in = combine(in, spec.parameters.payload->inertial);
    return in;
  };

  // ---- group the URDF links into rigid bodies ------------------------------------------
  // A body is a link reached by a movable joint (an arm joint, a finger) or the root, plus every
  // link attached to it by fixed or frozen joints (the wheels: the base moves through J_b, not
  // by rolling). Each member keeps its own inertial; the body's inertia is their rigid sum.
  struct Member {
    const urdf::Link* link;
    Pose pose;  // in the body's root link frame
  };
  struct Group {
    LinkDef::Type type = LinkDef::kFixed;
    int parent = -1;           // parent group; -1: the base_y link
    Pose origin;               // joint frame (= root link frame at q = 0) in the parent root frame
    Vec3 axis = Vec3::UnitZ(); // in the joint frame
    bool on_arm = false;
    int coordinate = -1;       // generalized coordinate, or -1
    int finger = -1;           // 0 left, 1 right, or -1
    std::vector<Member> members;
    LinkInertial inertial;
  };
  std::vector<Group> groups;
  std::function<void(const urdf::Link&, int, const Pose&)> collect = [&](const urdf::Link& link, int g,
                                                                          const Pose& pose) {
    groups[g].members.push_back({&link, pose});
    LinkInertial in = inertialOf(link);
    if (in.mass > 0.0) {
      in.com = pose.act(in.com);
      in.inertia = pose.R * in.inertia * pose.R.transpose();
      groups[g].inertial = combine(groups[g].inertial, in);
    }
    for (const auto& joint : link.child_joints) {
      const urdf::LinkConstSharedPtr child = urdf->getLink(joint->child_link_name);
      const Pose origin = pose * toPose(joint->parent_to_joint_origin_transform);
      const bool arm = arm_joints.count(joint->name) > 0;
      if (arm || joint->type == urdf::Joint::PRISMATIC) {
        Group c;
        c.type = arm ? LinkDef::kRevolute : LinkDef::kPrismatic;
        c.parent = g;
        c.origin = origin;
        c.axis = Vec3(joint->axis.x, joint->axis.y, joint->axis.z).normalized();
        c.on_arm = true;
        if (arm) {
          c.coordinate = model.coordinateIndex(joint->name);
        } else {
          // A finger: the gripper's two prismatic joints, told apart by their _l / _r suffix.
          const std::string& jn = joint->name;
          int f = robot.finger_link[0] < 0 ? 0 : 1;
          if (jn.size() > 2 && jn.compare(jn.size() - 2, 2, "_r") == 0) f = 1;
          if (jn.size() > 2 && jn.compare(jn.size() - 2, 2, "_l") == 0) f = 0;
          if (robot.finger_link[f] >= 0)
            throw Error(file + ": expected two prismatic finger joints (_l, _r), found another (\"" + jn + "\")");
          if (!joint->limits || !(joint->limits->upper > joint->limits->lower) || !(joint->limits->effort > 0.0))
            throw Error(file + ": finger joint \"" + jn + "\": expected <limit lower upper effort velocity>");
          robot.finger_link[f] = 0;  // placeholder until the Bullet index is known
          robot.finger_upper = robot.finger_link[1 - f] >= 0 ? std::min(robot.finger_upper, joint->limits->upper)
                                                             : joint->limits->upper;
          robot.finger_force = spec.finger_force > 0.0 ? spec.finger_force : joint->limits->effort;
          robot.finger_speed = spec.finger_speed > 0.0 ? spec.finger_speed : joint->limits->velocity;
          c.finger = f;
        }
        groups.push_back(c);
        collect(*child, static_cast<int>(groups.size()) - 1, Pose::identity());
      } else {
        collect(*child, g, origin);  // fixed, or frozen at q = 0
      }
    }
  };
  const urdf::LinkConstSharedPtr root = urdf->getRoot();
  {
    Group base;
    base.type = LinkDef::kRevolute;
    base.coordinate = 2;
    groups.push_back(base);
  }
  collect(*root, 0, Pose::identity());
  if (robot.finger_link[0] < 0 || robot.finger_link[1] < 0)
    throw Error(file + ": expected two prismatic finger joints (the gripper)");

  // ---- link definitions: base_x, base_y, one per body, then rotors ----------------------
  std::vector<LinkDef> defs(2);
  defs[0].type = LinkDef::kPrismatic;
  defs[0].axis = btVector3(1, 0, 0);
  defs[1].type = LinkDef::kPrismatic;
  defs[1].parent = 0;
  defs[1].axis = btVector3(0, 1, 0);
  robot.coord_link[0] = 0;
  robot.coord_link[1] = 1;
  robot.rotor_link.fill(-1);
  robot.gear.fill(0.0);
  std::vector<Pose> frame(groups.size());  // Bullet frame (CoM, principal axes) in the root link frame
  std::vector<int> bt_of_group(groups.size());
  robot.links.clear();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const Group& G = groups[g];
    const PrincipalFrame pf = principalFrame(G.inertial);
    frame[g] = pf.frame;
    // Joint frame in the parent Bullet frame (base_y's frame is its joint frame).
    const Pose joint_in_parent = G.parent < 0 ? Pose::identity() : frame[G.parent].inverse() * G.origin;
    LinkDef d;
    d.type = G.type;
    d.parent = G.parent < 0 ? 1 : bt_of_group[G.parent];
    d.mass = G.inertial.mass;
    d.moments = pf.moments;
    const Mat3 R_pc = joint_in_parent.R * pf.frame.R;  // child Bullet frame in the parent Bullet frame
    d.rot_parent_to_this = quatOf(Mat3(R_pc.transpose()));
    d.parent_com_to_pivot = toBt(joint_in_parent.p);
    d.pivot_to_com = toBt(Vec3(pf.frame.R.transpose() * pf.frame.p));
    d.axis = toBt(Vec3(pf.frame.R.transpose() * G.axis));
    d.urdf_link = G.members.front().link;
    d.on_arm = G.on_arm;
    defs.push_back(d);
    const int index = static_cast<int>(defs.size()) - 1;
    bt_of_group[g] = index;
    for (const Member& m : G.members) robot.links.push_back({m.link->name, index, toBt(pf.frame.inverse() * m.pose)});
    if (G.coordinate >= 0) robot.coord_link[G.coordinate] = index;
    if (G.finger >= 0) robot.finger_link[G.finger] = index;
    if (G.coordinate >= kNumBaseDof && spec.rotor_inertia && model.armature[G.coordinate] > 0.0) {
      LinkDef rotor;  // isotropic rotor on the joint axis, carried by the joint's parent body
      const int k = G.coordinate;
      rotor.type = LinkDef::kRevolute;
      rotor.parent = d.parent;
      rotor.moments = Vec3::Constant(model.actuation[k].rotor_inertia);
      rotor.axis = toBt(Vec3(joint_in_parent.R * G.axis));
      rotor.parent_com_to_pivot = toBt(joint_in_parent.p);
      defs.push_back(rotor);
      robot.rotor_link[k - kNumBaseDof] = static_cast<int>(defs.size()) - 1;
      robot.gear[k - kNumBaseDof] = model.actuation[k].gear_ratio;
    }
  }
  auto linkIdOf = [&](const std::string& name) {
    for (std::size_t i = 0; i < robot.links.size(); ++i)
      if (robot.links[i].name == name) return static_cast<int>(i);
    return -1;
  };
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (groups[g].finger >= 0) robot.finger_link_id[groups[g].finger] = linkIdOf(groups[g].members.front().link->name);
  robot.ee_link_id = linkIdOf("end_effector");
  if (robot.ee_link_id < 0) throw Error(file + ": expected a link named \"end_effector\"");

  // ---- the multibody -----------------------------------------------------------------
  const int n = static_cast<int>(defs.size());
  robot.mb = std::make_unique<btMultiBody>(n, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true, /*canSleep=*/false);
  btMultiBody& mb = *robot.mb;
  mb.setBasePos(btVector3(0, 0, 0));
  mb.setWorldToBaseRot(btQuaternion::getIdentity());
  for (int i = 0; i < n; ++i) {
    const LinkDef& d = defs[i];
    const btVector3 inertia = toBt(d.moments);
    switch (d.type) {
      case LinkDef::kFixed:
        mb.setupFixed(i, d.mass, inertia, d.parent, d.rot_parent_to_this, d.parent_com_to_pivot, d.pivot_to_com);
        break;
      case LinkDef::kRevolute:
        mb.setupRevolute(i, d.mass, inertia, d.parent, d.rot_parent_to_this, d.axis, d.parent_com_to_pivot,
                         d.pivot_to_com, true);
        break;
      case LinkDef::kPrismatic:
        mb.setupPrismatic(i, d.mass, inertia, d.parent, d.rot_parent_to_this, d.axis, d.parent_com_to_pivot,
                          d.pivot_to_com, true);
        break;
    }
  }
  mb.finalizeMultiDof();
  // Bullet's defaults would change the dynamics: link damping 0.04 and a 100 rad/s clamp on
  // every coordinate (rotors spin at gear ratio x joint speed). Both off.
  mb.setLinearDamping(0.0);
  mb.setAngularDamping(0.0);
  mb.setMaxCoordinateVelocity(BT_LARGE_FLOAT);
  mb.setUseGyroTerm(true);
  mb.setHasSelfCollision(false);
  mb.setCanSleep(false);
  mb.setUserIndex(robot_index);
  world.addMultiBody(&mb);

  // ---- colliders: one compound per body, a child per URDF <collision> of its members --------
  robot.pieces.clear();
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const int i = bt_of_group[g];
    auto compound = std::make_unique<btCompoundShape>(/*enableDynamicAabbTree=*/false);
    const std::size_t first_piece = robot.pieces.size();
    for (const Member& m : groups[g].members) {
      std::vector<urdf::CollisionSharedPtr> cols = m.link->collision_array;
      if (cols.empty() && m.link->collision) cols.push_back(m.link->collision);
      for (const auto& c : cols) {
        if (!c->geometry) continue;
        std::unique_ptr<btConvexShape> shape = makeShape(*c->geometry, file + ": link \"" + m.link->name + "\"");
        shape->setMargin(config.collision_margin);
        const btTransform local = toBt(frame[g].inverse() * m.pose * toPose(c->origin));
        compound->addChildShape(local, shape.get());
        robot.pieces.push_back({shape.get(), nullptr, local, linkIdOf(m.link->name)});
        robot.shapes.push_back(std::move(shape));
      }
    }
    if (compound->getNumChildShapes() == 0) continue;
    auto collider = std::make_unique<btMultiBodyLinkCollider>(&mb, i);
    collider->setCollisionShape(compound.get());
    const bool finger = groups[g].finger >= 0;
    collider->setFriction(finger ? spec.finger_friction : 0.8);
    collider->setRestitution(0.0);
    collider->setRollingFriction(0.0);
    collider->setSpinningFriction(0.0);
    collider->setActivationState(DISABLE_DEACTIVATION);
    collider->setUserIndex(kKindRobotLink);
    collider->setUserIndex2(robot_index);
    collider->setUserIndex3(linkIdOf(groups[g].members.front().link->name));  // the body's root link
    const int group = groups[g].on_arm ? kGroupRobotArm : kGroupRobotBase;
    const int mask = groups[g].on_arm ? kMaskRobotArm : kMaskRobotBase;
    world.addCollisionObject(collider.get(), group, mask);
    mb.getLink(i).m_collider = collider.get();
    for (std::size_t p = first_piece; p < robot.pieces.size(); ++p) robot.pieces[p].owner = collider.get();
    robot.shapes.push_back(std::move(compound));
    robot.colliders.push_back(std::move(collider));
  }

  // ---- joint friction, brakes, hard stops, rotors, finger servos ---------------------------
  const double dt = config.dt;
  for (int k = 0; k < kNv; ++k) {
    const JointActuation& a = model.actuation[k];
    robot.viscous[k] = spec.joint_friction ? a.viscous_friction : 0.0;
    robot.coulomb[k] = spec.joint_friction ? a.coulomb_friction : 0.0;
    // Coulomb friction: a velocity motor to zero whose impulse is bounded by tau_c dt (stiction
    // and sliding friction in one constraint). Its bound is raised by the brake in holdRobot.
    auto motor = std::make_unique<JointMotor>(&mb, robot.coord_link[k], 0.0, robot.coulomb[k] * dt);
    motor->setVelocityTarget(0.0, 1.0);
    motor->setPositionTarget(0.0, 0.0);
    robot.brake[k] = motor.get();
    robot.constraints.push_back(std::move(motor));
  }
  if (spec.joint_hard_stops) {
    for (int k = kNumBaseDof; k < kNv; ++k) {
      const JointLimits& lim = model.limits[k];
      robot.constraints.push_back(
          std::make_unique<JointLimit>(&mb, robot.coord_link[k], lim.lower, lim.upper));
    }
  }
  for (int f = 0; f < 2; ++f) {
    robot.constraints.push_back(
        std::make_unique<JointLimit>(&mb, robot.finger_link[f], 0.0, robot.finger_upper));
    auto motor = std::make_unique<JointMotor>(&mb, robot.finger_link[f], 0.0, robot.finger_force * dt);
    motor->setVelocityTarget(0.0, 1.0);
    motor->setPositionTarget(0.0, 0.0);
    robot.finger_motor[f] = motor.get();
    robot.constraints.push_back(std::move(motor));
  }
  for (int j = 0; j < kNumArmDof; ++j) {
    if (robot.rotor_link[j] < 0) continue;
    // Rotor velocity = N * joint velocity: qd_rotor + (-N) qd_joint = 0 (velocity level, no ERP).
    auto gear = std::make_unique<btMultiBodyGearConstraint>(&mb, robot.rotor_link[j], &mb,
                                                            robot.coord_link[kNumBaseDof + j], btVector3(0, 0, 0),
                                                            btVector3(0, 0, 0), btMatrix3x3::getIdentity(),
                                                            btMatrix3x3::getIdentity());
    gear->setGearRatio(-robot.gear[j]);
    gear->setErp(0.0);
    gear->setMaxAppliedImpulse(1e3);
    robot.constraints.push_back(std::move(gear));
  }
  for (auto& c : robot.constraints) {
    c->finalizeMultiDof();
    world.addMultiBodyConstraint(c.get());
  }

  robot.effort_limit.head<kNumWheels>().setConstant(model.base.wheel_effort);
  for (int j = 0; j < kNumArmDof; ++j) robot.effort_limit[kNumWheels + j] = model.limits[kNumBaseDof + j].effort;
}

void readState(const Robot& robot, VecN& q, VecN& qd) {
  for (int k = 0; k < kNv; ++k) {
    q[k] = robot.mb->getJointPos(robot.coord_link[k]);
    qd[k] = robot.mb->getJointVel(robot.coord_link[k]);
  }
}

void writeState(Robot& robot, const VecN& q, const VecN& qd) {
  btMultiBody& mb = *robot.mb;
  for (int k = 0; k < kNv; ++k) {
    mb.setJointPos(robot.coord_link[k], q[k]);
    mb.setJointVel(robot.coord_link[k], qd[k]);
  }
  for (int j = 0; j < kNumArmDof; ++j) {
    if (robot.rotor_link[j] < 0) continue;
    mb.setJointPos(robot.rotor_link[j], robot.gear[j] * q[kNumBaseDof + j]);
    mb.setJointVel(robot.rotor_link[j], robot.gear[j] * qd[kNumBaseDof + j]);
  }
  updateKinematics(robot);
}

void updateKinematics(Robot& robot) {
  robot.mb->forwardKinematics(robot.scratch_q, robot.scratch_v);
  robot.mb->updateCollisionObjectWorldTransforms(robot.scratch_q, robot.scratch_v);
}

}  // namespace rhid::sim::detail
