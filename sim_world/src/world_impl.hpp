#pragma once
// Internals of rhid::sim::World (not installed; Bullet types live only here and in src/).

#include <btBulletDynamicsCommon.h>

#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rhid/model/data.hpp"
#include "rhid/sim/world.hpp"

namespace rhid::sim::detail {

// ---- conversions -------------------------------------------------------------------
inline btVector3 toBt(const Vec3& v) { return btVector3(v.x(), v.y(), v.z()); }
inline Vec3 toEigen(const btVector3& v) { return Vec3(v.x(), v.y(), v.z()); }
inline btMatrix3x3 toBt(const Mat3& R) {
  return btMatrix3x3(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
}
inline Mat3 toEigen(const btMatrix3x3& m) {
  Mat3 R;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R(i, j) = m[i][j];
  return R;
}
inline btTransform toBt(const Pose& p) { return btTransform(toBt(p.R), toBt(p.p)); }
inline Pose toPose(const btTransform& t) { return {toEigen(t.getBasis()), toEigen(t.getOrigin())}; }
inline btQuaternion quatOf(const Mat3& R) {
  btQuaternion q;
  toBt(R).getRotation(q);
  return q;
}

// What a collision object is: stored in its user indices.
enum ObjectKind : int { kKindFloor = 1, kKindObstacle = 2, kKindObject = 3, kKindRobotLink = 4 };

// Collision filter groups (Bullet: a and b collide if (a.group & b.mask) && (b.group & a.mask)).
enum CollisionGroup : int {
  kGroupFloor = 1 << 6,
  kGroupObstacle = 1 << 7,
  kGroupObject = 1 << 8,
  kGroupRobotBase = 1 << 9,   // chassis, wheels, plate, arm mount: carried by the planar joint
  kGroupRobotArm = 1 << 10,   // arm links, palm, fingers
};
inline constexpr int kMaskFloor = kGroupObject | kGroupRobotArm;
inline constexpr int kMaskObstacle = kGroupObject | kGroupRobotBase | kGroupRobotArm;
inline constexpr int kMaskObject = kGroupFloor | kGroupObstacle | kGroupObject | kGroupRobotBase | kGroupRobotArm;
inline constexpr int kMaskRobotBase = kGroupObstacle | kGroupObject | kGroupRobotBase | kGroupRobotArm;
inline constexpr int kMaskRobotArm = kGroupFloor | kGroupObstacle | kGroupObject | kGroupRobotBase | kGroupRobotArm;

// Bullet puts a joint motor into the simulation island of its own link's collider and drops
// it (island -1) when that link has none, as the massless base_x / base_y / base_footprint
// links do. The whole multibody is one island, so any collider's island is the right one.
inline int multiBodyIsland(const btMultiBody* mb) {
  if (const btMultiBodyLinkCollider* c = mb->getBaseCollider()) return c->getIslandTag();
  for (int i = 0; i < mb->getNumLinks(); ++i)
    if (mb->getLink(i).m_collider) return mb->getLink(i).m_collider->getIslandTag();
  return -1;
}

class JointMotor : public btMultiBodyJointMotor {
 public:
  using btMultiBodyJointMotor::btMultiBodyJointMotor;
  int getIslandIdA() const override { return multiBodyIsland(m_bodyA); }
  int getIslandIdB() const override { return multiBodyIsland(m_bodyB); }
};

// A hard stop. Bullet creates a bound's row only in a step that starts at or past the bound (its
// position, q - lower or upper - q, at most 0). A bound without a row this step keeps no stored
// impulse: the warm start of its next row must not come from an old contact with the stop.
class JointLimit : public btMultiBodyJointLimitConstraint {
 public:
  using btMultiBodyJointLimitConstraint::btMultiBodyJointLimitConstraint;
  int getIslandIdA() const override { return multiBodyIsland(m_bodyA); }
  int getIslandIdB() const override { return multiBodyIsland(m_bodyB); }
  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override {
    btMultiBodyJointLimitConstraint::createConstraintRows(rows, data, info);
    for (int row = 0; row < getNumRows(); ++row)
      if (getPosition(row) > 0) internalSetAppliedImpulse(row, 0.0);
  }
};

// A convex piece of a collision object, for the distance queries.
struct ConvexPiece {
  const btConvexShape* shape = nullptr;
  const btCollisionObject* owner = nullptr;
  btTransform local = btTransform::getIdentity();  // in the owner's frame
  int link = -1;                                   // robot link id (robots only)
};

// One URDF link of a robot: which Bullet link carries it and where its frame is.
struct LinkInfo {
  std::string name;
  int bt_link = -1;
  btTransform urdf_in_bt = btTransform::getIdentity();  // URDF link frame in the Bullet link (CoM) frame
};

struct GraspTrack {
  bool left = false, right = false, held = false;
  double left_force = 0.0, right_force = 0.0;
  Vec3 reference = Vec3::Zero();
  Vec3 relative = Vec3::Zero();
  double slip = 0.0;
  Vec3 pad_reference = Vec3::Zero();
  Vec3 pad_relative = Vec3::Zero();
  double pad_slip = 0.0;
};

struct Robot {
  std::string name;
  std::unique_ptr<Model> model;  // the plant's own model (true parameters)
  std::unique_ptr<Data> data;
  RobotSpec spec;

  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> constraints;
  std::vector<LinkInfo> links;
  std::vector<ConvexPiece> pieces;

  std::array<int, kNv> coord_link{};                   // Bullet link of each generalized coordinate
  std::array<JointMotor*, kNv> brake{};     // Coulomb friction / hold brake motors
  std::array<double, kNv> viscous{}, coulomb{};
  std::array<double, kNv> hold_brake{};                // extra brake torque in hold, N m or N
  std::array<int, kNumArmDof> rotor_link{};            // -1: no rotor
  std::array<double, kNumArmDof> gear{};

  std::array<int, 2> finger_link{-1, -1};              // Bullet links (left, right)
  std::array<int, 2> finger_link_id{-1, -1};           // LinkInfo ids
  std::array<JointMotor*, 2> finger_motor{};
  double finger_upper = 0.0, finger_force = 0.0, finger_speed = 0.0;
  double finger_target = 0.0;                          // per finger, m
  int ee_link_id = -1;

  VecA command = VecA::Zero();
  VecA applied = VecA::Zero();
  VecA effort_limit = VecA::Zero();
  bool holding = false;
  ActuatorStats stats;
  ContactReport contacts;
  std::vector<GraspTrack> grasps;  // per object

  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_v;
};

struct Obstacle {
  std::string name;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::unique_ptr<btRigidBody> body;
  std::vector<ConvexPiece> pieces;
  bool kinematic = false;
  std::function<Pose(double)> trajectory;
};

struct Object {
  std::string name;
  std::unique_ptr<btCollisionShape> shape;
  std::unique_ptr<btRigidBody> body;
  std::vector<ConvexPiece> pieces;  // its one shape, for the distance queries
};

// Builds a robot's multibody from its URDF (robot_builder.cpp).
void buildRobot(Robot& robot, const RobotSpec& spec, const WorldConfig& config, btMultiBodyDynamicsWorld& world,
                int robot_index);

// Reads / writes the Bullet state in the model's coordinate order.
void readState(const Robot& robot, VecN& q, VecN& qd);
void writeState(Robot& robot, const VecN& q, const VecN& qd);
void updateKinematics(Robot& robot);

}  // namespace rhid::sim::detail
