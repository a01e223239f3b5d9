#include "rhid/sim/world.hpp"

#include <algorithm>
#include <cmath>

#include "rhid/common/alloc_probe.hpp"
#include "rhid/common/error.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/base_kinematics.hpp"
#include "world_impl.hpp"

namespace rhid::sim {

using namespace detail;

namespace {

constexpr double kContactTolerance = 1e-4;  // m: a manifold point this close counts as a contact
constexpr double kFingerServoGain = 50.0;   // 1/s: finger velocity target = gain * position error

std::unique_ptr<btConvexShape> makePrimitive(const Shape& s, double margin) {
  std::unique_ptr<btConvexShape> shape;
  if (s.type == ShapeType::kBox) {
    if (!(s.half_extents.minCoeff() > 0.0)) throw Error("box shape: half extents must be positive");
    shape = std::make_unique<btBoxShape>(toBt(s.half_extents));
  } else {
    if (!(s.radius > 0.0) || !(s.half_height > 0.0)) throw Error("cylinder shape: radius and half height must be positive");
    shape = std::make_unique<btCylinderShapeZ>(btVector3(s.radius, s.radius, s.half_height));
  }
  // A margin larger than a half extent would inflate the shape; Bullet keeps the outer size.
  shape->setMargin(std::min(margin, 0.25 * (s.type == ShapeType::kBox ? s.half_extents.minCoeff()
                                                                        : std::min(s.radius, s.half_height))));
  return shape;
}

bool finitePose(const Pose& p) { return p.R.allFinite() && p.p.allFinite(); }

}  // namespace

struct World::Impl {
  WorldConfig config;
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::unique_ptr<btCollisionShape> floor_shape;
  std::unique_ptr<btRigidBody> floor;
  std::vector<std::unique_ptr<Robot>> robots;
  std::vector<std::unique_ptr<Obstacle>> obstacles;
  std::vector<std::unique_ptr<Object>> objects;
  double time = 0.0;
  std::int64_t steps = 0;

  // Distance scratch (GJK), reused by every query.
  mutable btVoronoiSimplexSolver simplex;
  mutable btGjkEpaPenetrationDepthSolver epa;

  ~Impl() {
    for (auto& r : robots) {
      for (auto& c : r->constraints) world->removeMultiBodyConstraint(c.get());
      for (auto& c : r->colliders) world->removeCollisionObject(c.get());
      world->removeMultiBody(r->mb.get());
    }
    for (auto& o : obstacles) world->removeRigidBody(o->body.get());
    for (auto& o : objects) world->removeRigidBody(o->body.get());
    if (floor) world->removeRigidBody(floor.get());
    world.reset();
  }

  Robot& robot(int i) const {
    if (i < 0 || i >= static_cast<int>(robots.size())) throw Error("sim world: no robot with index " + std::to_string(i));
    return *robots[i];
  }
  Obstacle& obstacle(int i) const {
    if (i < 0 || i >= static_cast<int>(obstacles.size()))
      throw Error("sim world: no obstacle with index " + std::to_string(i));
    return *obstacles[i];
  }
  Object& object(int i) const {
    if (i < 0 || i >= static_cast<int>(objects.size())) throw Error("sim world: no object with index " + std::to_string(i));
    return *objects[i];
  }

  Pose linkPose(const Robot& r, int id) const {
    const LinkInfo& l = r.links[id];
    return toPose(r.mb->getLink(l.bt_link).m_cachedWorldTransform * l.urdf_in_bt);
  }

  void setBrakes(Robot& r, bool hold) {
    for (int k = 0; k < kNv; ++k)
      r.brake[k]->setMaxAppliedImpulse((r.coulomb[k] + (hold ? r.hold_brake[k] : 0.0)) * config.dt);
  }

  void applyRobotForces(Robot& r) {
    VecN q, qd;
    readState(r, q, qd);
    const Model& model = *r.model;
    if (r.holding) {
      // Gravity compensation from the true model, through the actuators (eq. 79) and their limits.
      const VecN& g = computeGeneralizedGravity(model, *r.data, q);
      VecA tau_a = distributeTorque(model.base, q[2], g);
      r.applied = tau_a.cwiseMax(-r.effort_limit).cwiseMin(r.effort_limit);
    } else {
      r.applied = r.command;
    }
    // F_b = J_b tau_b in the base frame, rotated by the yaw into the world x/y joints (79)-(80).
    VecN tau = generalizedTorque(model.base, q[2], r.applied);
    for (int k = 0; k < kNv; ++k) tau[k] -= r.viscous[k] * qd[k];  // viscous friction
    for (int k = 0; k < kNv; ++k) r.mb->addJointTorque(r.coord_link[k], tau[k]);
    // Finger servo: velocity toward the target, force bounded by the motor's impulse limit.
    for (int f = 0; f < 2; ++f) {
      const double e = r.finger_target - r.mb->getJointPos(r.finger_link[f]);
      const double v = std::clamp(kFingerServoGain * e, -r.finger_speed, r.finger_speed);
      r.finger_motor[f]->setVelocityTarget(v, 1.0);
    }
  }

  // Drops the contact points of every pair with a body of this kind and index (a robot's links,
  // an object): a state set from outside starts without the old contacts' stored impulses.
  // Bullet finds the pairs that still touch again in the next step's collision detection.
  void forgetContacts(int kind, int index) {
    for (int m = 0; m < dispatcher->getNumManifolds(); ++m) {
      btPersistentManifold* pm = dispatcher->getManifoldByIndexInternal(m);
      for (const btCollisionObject* o : {pm->getBody0(), pm->getBody1()})
        if (o->getUserIndex() == kind && o->getUserIndex2() == index) {
          dispatcher->clearManifold(pm);
          break;
        }
    }
  }

  void collectContacts() {
    for (auto& r : robots) {
      r->contacts = ContactReport{};
      for (auto& g : r->grasps) {
        g.left = g.right = false;
        g.left_force = g.right_force = 0.0;
      }
    }
    const int n = dispatcher->getNumManifolds();
    for (int m = 0; m < n; ++m) {
      const btPersistentManifold* pm = dispatcher->getManifoldByIndexInternal(m);
      int points = 0;
      double impulse = 0.0;
      for (int p = 0; p < pm->getNumContacts(); ++p) {
        const btManifoldPoint& pt = pm->getContactPoint(p);
        if (pt.getDistance() <= kContactTolerance) {
          ++points;
          impulse += pt.getAppliedImpulse();
        }
      }
      if (points == 0) continue;
      const btCollisionObject* side[2] = {pm->getBody0(), pm->getBody1()};
      for (int s = 0; s < 2; ++s) {
        const btCollisionObject* a = side[s];
        const btCollisionObject* b = side[1 - s];
        if (a->getUserIndex() != kKindRobotLink) continue;
        Robot& r = *robots[a->getUserIndex2()];
        switch (b->getUserIndex()) {
          case kKindFloor: r.contacts.floor_points += points; break;
          case kKindObstacle: r.contacts.obstacle_points += points; break;
          case kKindRobotLink:
            if (b->getUserIndex2() != a->getUserIndex2()) r.contacts.robot_points += points;
            break;
          case kKindObject: {
            r.contacts.object_points += points;
            GraspTrack& g = r.grasps[b->getUserIndex2()];
            const int link = a->getUserIndex3();
            if (link == r.finger_link_id[0]) {
              g.left = true;
              g.left_force += impulse / config.dt;
            } else if (link == r.finger_link_id[1]) {
              g.right = true;
              g.right_force += impulse / config.dt;
            }
            break;
          }
          default: break;
        }
      }
    }
    for (auto& r : robots) {
      const Pose ee = linkPose(*r, r->ee_link_id);
      const Vec3 pads =
          0.5 * (linkPose(*r, r->finger_link_id[0]).p + linkPose(*r, r->finger_link_id[1]).p);
      for (std::size_t o = 0; o < r->grasps.size(); ++o) {
        GraspTrack& g = r->grasps[o];
        const Vec3 p = toEigen(objects[o]->body->getWorldTransform().getOrigin());
        g.relative = ee.R.transpose() * (p - ee.p);
        g.pad_relative = ee.R.transpose() * (p - pads);
        const bool held = g.left && g.right;
        if (held && !g.held) {
          g.reference = g.relative;
          g.pad_reference = g.pad_relative;
        }
        g.held = held;
        g.slip = held ? (g.relative - g.reference).norm() : 0.0;
        g.pad_slip = held ? (g.pad_relative - g.pad_reference).norm() : 0.0;
      }
    }
  }

  // Closest points between two sets of convex pieces.
  DistanceResult distance(const std::vector<ConvexPiece>& a, const std::vector<ConvexPiece>& b, double max_distance,
                          bool b_is_robot) const {
    DistanceResult best;
    double bound = max_distance;
    for (const ConvexPiece& pa : a) {
      const btTransform ta = pa.owner->getWorldTransform() * pa.local;
      btVector3 amin, amax;
      pa.shape->getAabb(ta, amin, amax);
      for (const ConvexPiece& pb : b) {
        const btTransform tb = pb.owner->getWorldTransform() * pb.local;
        btVector3 bmin, bmax;
        pb.shape->getAabb(tb, bmin, bmax);
        // Lower bound of the distance from the boxes' gap.
        btVector3 gap(0, 0, 0);
        for (int i = 0; i < 3; ++i) gap[i] = std::max({btScalar(0), bmin[i] - amax[i], amin[i] - bmax[i]});
        if (gap.length() > bound) continue;
        btGjkPairDetector gjk(pa.shape, pb.shape, &simplex, &epa);
        btGjkPairDetector::ClosestPointInput in;
        in.m_transformA = ta;
        in.m_transformB = tb;
        btPointCollector out;
        gjk.getClosestPoints(in, out, nullptr);
        if (!out.m_hasResult) continue;
        const double d = out.m_distance;
        if (d < best.distance && d <= max_distance) {
          best.valid = true;
          best.distance = d;
          best.point_on_other = toEigen(out.m_pointInWorld);
          best.point_on_robot = toEigen(out.m_pointInWorld + out.m_normalOnBInWorld * out.m_distance);
          best.robot_link = pa.link;
          best.other_link = b_is_robot ? pb.link : -1;
          bound = std::min(bound, d);
        }
      }
    }
    return best;
  }
};

World::World(const WorldConfig& config) : impl_(std::make_unique<Impl>()) {
  if (!(config.dt > 0.0) || config.solver_iterations < 1 || !(config.collision_margin > 0.0) ||
      !(config.solver_residual_threshold >= 0.0))
    throw Error("sim world: expected dt > 0, solver_iterations >= 1, collision_margin > 0 and "
                "solver_residual_threshold >= 0");
  Impl& w = *impl_;
  w.config = config;
  w.collision_config = std::make_unique<btDefaultCollisionConfiguration>();
  w.dispatcher = std::make_unique<btCollisionDispatcher>(w.collision_config.get());
  w.broadphase = std::make_unique<btDbvtBroadphase>();
  w.solver = std::make_unique<btMultiBodyConstraintSolver>();
  w.world = std::make_unique<btMultiBodyDynamicsWorld>(w.dispatcher.get(), w.broadphase.get(), w.solver.get(),
                                                      w.collision_config.get());
  w.world->setGravity(toBt(config.gravity));
  btContactSolverInfo& info = w.world->getSolverInfo();
  info.m_numIterations = config.solver_iterations;
  info.m_leastSquaresResidualThreshold = config.solver_residual_threshold;
  if (config.solver_warm_start) {
    info.m_solverMode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
    info.m_articulatedWarmstartingFactor = 1.0;
  }
  info.m_timeStep = config.dt;
  // Each simulation island (a robot with what touches it, a resting box) is solved on its own,
  // with its own early exit: Bullet merges islands until a batch holds more than this many
  // constraints and contact manifolds (128 by default), and with 0 every island with any is a
  // batch. Robots apart from each other then do not share a solver loop (one robot's result
  // no longer depends on how the other's rows converge), and an island that converges stops.
  info.m_minimumSolverBatchSize = 0;
  if (config.floor) {
    auto shape = std::make_unique<btBoxShape>(btVector3(50.0, 50.0, 0.05));
    shape->setMargin(config.collision_margin);
    btRigidBody::btRigidBodyConstructionInfo ci(0.0, nullptr, shape.get());
    ci.m_startWorldTransform = btTransform(btQuaternion::getIdentity(), btVector3(0, 0, -0.05));
    ci.m_friction = config.floor_friction;
    w.floor = std::make_unique<btRigidBody>(ci);
    w.floor->setUserIndex(kKindFloor);
    w.floor->setUserIndex2(-1);
    w.world->addRigidBody(w.floor.get(), kGroupFloor, kMaskFloor);
    w.floor_shape = std::move(shape);
  }
}

World::~World() = default;

int World::addRobot(const RobotSpec& spec) {
  Impl& w = *impl_;
  for (const auto& r : w.robots)
    if (r->name == spec.name) throw Error("sim world: a robot named \"" + spec.name + "\" exists already");
  if (!spec.q0.allFinite() || !std::isfinite(spec.gripper_opening0))
    throw Error("sim world: robot \"" + spec.name + "\": q0 and gripper_opening0 must be finite");
  auto robot = std::make_unique<Robot>();
  const int index = static_cast<int>(w.robots.size());
  buildRobot(*robot, spec, w.config, *w.world, index);
  Robot& r = *robot;
  r.grasps.resize(w.objects.size());
  // Traction-limited base brake for holdRobot: mu m g per axis, mu m g sqrt(l^2 + d^2) in yaw.
  const Model& model = *r.model;
  const double traction = w.config.floor_friction * model.totalMass() * std::abs(w.config.gravity.z());
  r.hold_brake[0] = r.hold_brake[1] = traction;
  r.hold_brake[2] = traction * std::hypot(model.base.half_length, model.base.half_width);
  w.robots.push_back(std::move(robot));
  writeState(r, spec.q0, VecN::Zero());
  const double half = std::clamp(spec.gripper_opening0 / 2.0, 0.0, r.finger_upper);
  r.finger_target = half;
  for (int f = 0; f < 2; ++f) {
    r.mb->setJointPos(r.finger_link[f], half);
    r.mb->setJointVel(r.finger_link[f], 0.0);
  }
  updateKinematics(r);
  return index;
}

int World::addObstacle(const ObstacleSpec& spec) {
  Impl& w = *impl_;
  if (spec.parts.empty()) throw Error("sim world: obstacle \"" + spec.name + "\" has no shapes");
  if (!finitePose(spec.pose)) throw Error("sim world: obstacle \"" + spec.name + "\": pose must be finite");
  auto o = std::make_unique<Obstacle>();
  o->name = spec.name;
  o->kinematic = spec.kinematic;
  btCollisionShape* top = nullptr;
  std::vector<std::pair<btConvexShape*, btTransform>> parts;
  for (const auto& [shape, pose] : spec.parts) {
    auto s = makePrimitive(shape, w.config.collision_margin);
    parts.push_back({s.get(), toBt(pose)});
    o->shapes.push_back(std::move(s));
  }
  const bool single = parts.size() == 1 && parts[0].second == btTransform::getIdentity();
  if (single) {
    top = parts[0].first;
  } else {
    auto compound = std::make_unique<btCompoundShape>(false);
    for (auto& [s, t] : parts) compound->addChildShape(t, s);
    top = compound.get();
    o->shapes.push_back(std::move(compound));
  }
  btRigidBody::btRigidBodyConstructionInfo ci(0.0, nullptr, top);
  ci.m_startWorldTransform = toBt(spec.pose);
  ci.m_friction = spec.friction;
  o->body = std::make_unique<btRigidBody>(ci);
  if (spec.kinematic) {
    o->body->setCollisionFlags(o->body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
    o->body->setActivationState(DISABLE_DEACTIVATION);
  }
  const int index = static_cast<int>(w.obstacles.size());
  o->body->setUserIndex(kKindObstacle);
  o->body->setUserIndex2(index);
  for (auto& [s, t] : parts) o->pieces.push_back({s, o->body.get(), single ? btTransform::getIdentity() : t, -1});
  w.world->addRigidBody(o->body.get(), kGroupObstacle, kMaskObstacle);
  w.obstacles.push_back(std::move(o));
  return index;
}

int World::addStaticBox(const std::string& name, const Vec3& half_extents, const Pose& pose) {
  ObstacleSpec s;
  s.name = name;
  s.parts.push_back({Shape::box(half_extents), Pose::identity()});
  s.pose = pose;
  return addObstacle(s);
}

int World::addStaticCylinder(const std::string& name, double radius, double half_height, const Pose& pose) {
  ObstacleSpec s;
  s.name = name;
  s.parts.push_back({Shape::cylinder(radius, half_height), Pose::identity()});
  s.pose = pose;
  return addObstacle(s);
}

int World::addBin(const std::string& name, const Pose& pose, const Eigen::Vector2d& outer_half_xy, double height,
                  double wall_thickness) {
  const double hx = outer_half_xy.x(), hy = outer_half_xy.y(), t = wall_thickness;
  if (!(t > 0.0) || !(height > t) || !(hx > t) || !(hy > t))
    throw Error("sim world: bin \"" + name + "\": expected height > wall_thickness > 0 and half sizes > wall_thickness");
  ObstacleSpec s;
  s.name = name;
  s.pose = pose;
  auto at = [](double x, double y, double z) {
    Pose p;
    p.p = Vec3(x, y, z);
    return p;
  };
  const double wall_h = (height - t) / 2.0, wall_z = t + wall_h;
  s.parts.push_back({Shape::box(Vec3(hx, hy, t / 2)), at(0, 0, t / 2)});                     // floor plate
  s.parts.push_back({Shape::box(Vec3(t / 2, hy, wall_h)), at(hx - t / 2, 0, wall_z)});       // +x wall
  s.parts.push_back({Shape::box(Vec3(t / 2, hy, wall_h)), at(-hx + t / 2, 0, wall_z)});      // -x wall
  s.parts.push_back({Shape::box(Vec3(hx - t, t / 2, wall_h)), at(0, hy - t / 2, wall_z)});   // +y wall
  s.parts.push_back({Shape::box(Vec3(hx - t, t / 2, wall_h)), at(0, -hy + t / 2, wall_z)});  // -y wall
  return addObstacle(s);
}

int World::addObject(const ObjectSpec& spec) {
  Impl& w = *impl_;
  if (!(spec.mass > 0.0) || !(spec.friction >= 0.0) || !finitePose(spec.pose))
    throw Error("sim world: object \"" + spec.name + "\": expected mass > 0, friction >= 0 and a finite pose");
  auto o = std::make_unique<Object>();
  o->name = spec.name;
  auto shape = makePrimitive(spec.shape, w.config.collision_margin);
  btVector3 inertia(0, 0, 0);
  shape->calculateLocalInertia(spec.mass, inertia);
  btRigidBody::btRigidBodyConstructionInfo ci(spec.mass, nullptr, shape.get(), inertia);
  ci.m_startWorldTransform = toBt(spec.pose);
  ci.m_friction = spec.friction;
  ci.m_restitution = 0.0;
  ci.m_linearDamping = 0.0;
  ci.m_angularDamping = 0.0;
  o->body = std::make_unique<btRigidBody>(ci);
  o->body->setActivationState(DISABLE_DEACTIVATION);
  const int index = static_cast<int>(w.objects.size());
  o->body->setUserIndex(kKindObject);
  o->body->setUserIndex2(index);
  w.world->addRigidBody(o->body.get(), kGroupObject, kMaskObject);
  o->pieces.push_back({shape.get(), o->body.get(), btTransform::getIdentity(), -1});
  o->shape = std::move(shape);
  w.objects.push_back(std::move(o));
  for (auto& r : w.robots) r->grasps.resize(w.objects.size());
  return index;
}

void World::setActuatorTorques(int robot, const VecA& tau_a) {
  Impl& w = *impl_;
  Robot& r = w.robot(robot);
  ++r.stats.commands;
  bool rejected = false;
  for (int i = 0; i < kNumActuators; ++i) {
    double t = tau_a[i];
    if (!std::isfinite(t)) {
      t = 0.0;
      ++r.stats.rejected[i];
      rejected = true;
    }
    const double lim = r.effort_limit[i];
    if (t > lim || t < -lim) {
      t = std::clamp(t, -lim, lim);
      ++r.stats.saturated[i];
    }
    r.command[i] = t;
  }
  if (rejected) ++r.stats.rejected_commands;
  if (r.holding) {
    r.holding = false;
    w.setBrakes(r, false);
  }
}

void World::setGripper(int robot, double opening) {
  Robot& r = impl_->robot(robot);
  if (!std::isfinite(opening)) {
    ++r.stats.rejected_gripper_commands;
    return;
  }
  r.finger_target = std::clamp(opening / 2.0, 0.0, r.finger_upper);
}

void World::openGripper(int robot) { setGripper(robot, 2.0 * impl_->robot(robot).finger_upper); }
void World::closeGripper(int robot) { setGripper(robot, 0.0); }

void World::holdRobot(int robot) {
  Impl& w = *impl_;
  Robot& r = w.robot(robot);
  VecN q, qd;
  readState(r, q, qd);
  const VecN& g = computeGeneralizedGravity(*r.model, *r.data, q);
  for (int k = kNumBaseDof; k < kNv; ++k) {
    const double effort = r.model->limits[k].effort;
    r.hold_brake[k] = std::max(effort - std::abs(g[k]), 0.1 * effort);  // what the motor has left
  }
  r.holding = true;
  w.setBrakes(r, true);
}

bool World::isHolding(int robot) const { return impl_->robot(robot).holding; }

void World::setRobotState(int robot, const VecN& q, const VecN& qd) {
  Robot& r = impl_->robot(robot);
  if (!q.allFinite() || !qd.allFinite()) throw Error("sim world: setRobotState: q and qd must be finite");
  writeState(r, q, qd);
  for (auto& g : r.grasps) g = GraspTrack{};
  // The stored impulses belong to the state before: none carries over to a state set anew.
  for (auto& c : r.constraints)
    for (int row = 0; row < c->getNumRows(); ++row) c->internalSetAppliedImpulse(row, 0.0);
  impl_->forgetContacts(kKindRobotLink, robot);
}

void World::setObjectPose(int object, const Pose& pose) {
  Object& o = impl_->object(object);
  if (!finitePose(pose)) throw Error("sim world: setObjectPose: pose must be finite");
  o.body->setWorldTransform(toBt(pose));
  o.body->setInterpolationWorldTransform(toBt(pose));
  o.body->setLinearVelocity(btVector3(0, 0, 0));
  o.body->setAngularVelocity(btVector3(0, 0, 0));
  o.body->setInterpolationLinearVelocity(btVector3(0, 0, 0));
  o.body->setInterpolationAngularVelocity(btVector3(0, 0, 0));
  impl_->forgetContacts(kKindObject, object);
}

void World::setObstaclePose(int obstacle, const Pose& pose) {
  Obstacle& o = impl_->obstacle(obstacle);
  if (!o.kinematic) throw Error("sim world: obstacle \"" + o.name + "\" is static; only kinematic obstacles move");
  if (!finitePose(pose)) return;  // a bad script value never reaches Bullet
  // Bullet derives the velocity from the interpolation transform (the previous pose) at the step.
  o.body->setWorldTransform(toBt(pose));
}

void World::setObstacleTrajectory(int obstacle, std::function<Pose(double)> trajectory) {
  Obstacle& o = impl_->obstacle(obstacle);
  if (!o.kinematic) throw Error("sim world: obstacle \"" + o.name + "\" is static; only kinematic obstacles move");
  o.trajectory = std::move(trajectory);
}

void World::step() {
  Impl& w = *impl_;
  const double t_next = w.time + w.config.dt;
  for (auto& o : w.obstacles)
    if (o->kinematic && o->trajectory) {
      const Pose p = o->trajectory(t_next);
      if (finitePose(p)) o->body->setWorldTransform(toBt(p));
    }
  for (auto& r : w.robots) w.applyRobotForces(*r);
  {
    // What Bullet allocates (new pairs' collision algorithms, solver pools growing to a larger
    // island) is counted apart when the allocation probe is preloaded.
    alloc_probe::InPhysics physics;
    w.world->stepSimulation(w.config.dt, 0, w.config.dt);
  }
  for (auto& r : w.robots) r->mb->forwardKinematics(r->scratch_q, r->scratch_v);
  w.collectContacts();
  w.time = t_next;
  ++w.steps;
}

double World::time() const { return impl_->time; }
std::int64_t World::stepCount() const { return impl_->steps; }
const WorldConfig& World::config() const { return impl_->config; }
int World::numRobots() const { return static_cast<int>(impl_->robots.size()); }
int World::numObstacles() const { return static_cast<int>(impl_->obstacles.size()); }
int World::numObjects() const { return static_cast<int>(impl_->objects.size()); }

int World::robotIndex(const std::string& name) const {
  for (std::size_t i = 0; i < impl_->robots.size(); ++i)
    if (impl_->robots[i]->name == name) return static_cast<int>(i);
  throw Error("sim world: no robot named \"" + name + "\"");
}
const std::string& World::robotName(int robot) const { return impl_->robot(robot).name; }
const Model& World::plantModel(int robot) const { return *impl_->robot(robot).model; }

RobotState World::robotState(int robot) const {
  const Robot& r = impl_->robot(robot);
  RobotState s;
  readState(r, s.q, s.qd);
  for (int f = 0; f < 2; ++f) {
    s.finger_q[f] = r.mb->getJointPos(r.finger_link[f]);
    s.finger_qd[f] = r.mb->getJointVel(r.finger_link[f]);
  }
  return s;
}

VecA World::appliedActuatorTorques(int robot) const { return impl_->robot(robot).applied; }
const ActuatorStats& World::actuatorStats(int robot) const { return impl_->robot(robot).stats; }

int World::linkId(int robot, const std::string& link) const {
  const Robot& r = impl_->robot(robot);
  for (std::size_t i = 0; i < r.links.size(); ++i)
    if (r.links[i].name == link) return static_cast<int>(i);
  throw Error("sim world: robot \"" + r.name + "\" has no link named \"" + link + "\"");
}

const std::string& World::linkName(int robot, int link_id) const {
  const Robot& r = impl_->robot(robot);
  if (link_id < 0 || link_id >= static_cast<int>(r.links.size())) throw Error("sim world: bad link id");
  return r.links[link_id].name;
}

Pose World::linkPose(int robot, int link_id) const {
  const Robot& r = impl_->robot(robot);
  if (link_id < 0 || link_id >= static_cast<int>(r.links.size())) throw Error("sim world: bad link id");
  return impl_->linkPose(r, link_id);
}

Pose World::linkPose(int robot, const std::string& link) const { return linkPose(robot, linkId(robot, link)); }

Pose World::objectPose(int object) const { return toPose(impl_->object(object).body->getWorldTransform()); }

Vec6 World::objectVelocity(int object) const {
  const btRigidBody& b = *impl_->object(object).body;
  Vec6 v;
  v << toEigen(b.getLinearVelocity()), toEigen(b.getAngularVelocity());
  return v;
}

Pose World::obstaclePose(int obstacle) const { return toPose(impl_->obstacle(obstacle).body->getWorldTransform()); }
const std::string& World::obstacleName(int obstacle) const { return impl_->obstacle(obstacle).name; }

DistanceResult World::distanceToObstacle(int robot, int obstacle, double max_distance) const {
  return impl_->distance(impl_->robot(robot).pieces, impl_->obstacle(obstacle).pieces, max_distance, false);
}

DistanceResult World::distanceBetweenRobots(int robot_a, int robot_b, double max_distance) const {
  if (robot_a == robot_b) throw Error("sim world: distanceBetweenRobots needs two different robots");
  return impl_->distance(impl_->robot(robot_a).pieces, impl_->robot(robot_b).pieces, max_distance, true);
}

DistanceResult World::distanceFromObject(int object, BodyKind other, int index, double max_distance) const {
  const Impl& w = *impl_;
  const std::vector<ConvexPiece>& a = w.object(object).pieces;
  switch (other) {
    case BodyKind::kRobot: return w.distance(a, w.robot(index).pieces, max_distance, true);
    case BodyKind::kObstacle: return w.distance(a, w.obstacle(index).pieces, max_distance, false);
    case BodyKind::kObject:
      if (index == object) throw Error("sim world: distanceFromObject needs two different objects");
      return w.distance(a, w.object(index).pieces, max_distance, false);
    case BodyKind::kFloor: {
      // The floor as the half-space z <= 0 (its box is finite, and an object far below it is
      // still under the floor): the height of the object's lowest point.
      if (!w.floor) return {};
      const ConvexPiece& piece = a.front();
      const btTransform t = piece.owner->getWorldTransform() * piece.local;
      const btVector3 lowest = t(piece.shape->localGetSupportingVertex(t.getBasis().transpose() * btVector3(0, 0, -1)));
      DistanceResult d;
      d.distance = lowest.z();
      if (!(d.distance <= max_distance)) return {};
      d.valid = true;
      d.point_on_robot = toEigen(lowest);
      d.point_on_other = Vec3(lowest.x(), lowest.y(), 0.0);
      return d;
    }
  }
  return {};
}

const ContactReport& World::contacts(int robot) const { return impl_->robot(robot).contacts; }

GraspState World::grasp(int robot, int object) const {
  const Robot& r = impl_->robot(robot);
  impl_->object(object);
  const GraspTrack& g = r.grasps[object];
  GraspState s;
  s.left_contact = g.left;
  s.right_contact = g.right;
  s.held = g.left && g.right;
  s.left_force = g.left_force;
  s.right_force = g.right_force;
  s.object_in_ee = g.relative;
  s.slip = g.slip;
  s.pad_slip = g.pad_slip;
  return s;
}

}  // namespace rhid::sim
