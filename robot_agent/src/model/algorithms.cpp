#include "rhid/model/algorithms.hpp"

#include <cmath>

#include "rhid/model/sincos.hpp"

namespace rhid {

namespace {

// Spatial algebra in world coordinates (Featherstone, "Rigid Body Dynamics Algorithms", ch. 2).
// Motion cross product v x m.
inline Vec6 crossMotion(const Vec6& v, const Vec6& m) {
  Vec6 out;
  const Vec3 w = v.head<3>(), vo = v.tail<3>(), mw = m.head<3>(), mv = m.tail<3>();
  out.head<3>() = w.cross(mw);
  out.tail<3>() = w.cross(mv) + vo.cross(mw);
  return out;
}

// Force cross product v x* f.
inline Vec6 crossForce(const Vec6& v, const Vec6& f) {
  Vec6 out;
  const Vec3 w = v.head<3>(), vo = v.tail<3>(), n = f.head<3>(), fl = f.tail<3>();
  out.head<3>() = w.cross(n) + vo.cross(fl);
  out.tail<3>() = w.cross(fl);
  return out;
}

// Spatial inertia (mass, h = m c, I about the origin) times a motion vector.
inline Vec6 applyInertia(double mass, const Vec3& h, const Mat3& I_O, const Vec6& m) {
  Vec6 out;
  const Vec3 mw = m.head<3>(), mv = m.tail<3>();
  out.head<3>() = I_O * mw + h.cross(mv);
  out.tail<3>() = mass * mv - h.cross(mw);
  return out;
}

// The coordinate axis (0, 1, 2) a unit vector is, with its sign; -1 for any other direction.
inline int coordinateAxis(const Vec3& axis, double& sign) {
  const double x = axis.x(), y = axis.y(), z = axis.z();
  int a = -1;
  if (y == 0.0 && z == 0.0) a = 0;
  else if (x == 0.0 && z == 0.0) a = 1;
  else if (x == 0.0 && y == 0.0) a = 2;
  if (a < 0 || (axis[a] != 1.0 && axis[a] != -1.0)) return -1;
  sign = axis[a];
  return a;
}

// R Rot(axis, q) for a unit axis, with sin q and cos q given. About a coordinate axis a (+-x,
// +-y, +-z: every joint of the robots here) only two columns change, c R_i + s R_j and
// c R_j - s R_i; other axes go through the axis-angle formula.
inline Mat3 rotateAbout(const Mat3& R, int a, double sign, const Vec3& axis, double q, double sin_q, double cos_q) {
  if (a < 0) return R * Eigen::AngleAxisd(q, axis).toRotationMatrix();
  const int i = (a + 1) % 3, j = (a + 2) % 3;  // e_i -> c e_i + s e_j, e_j -> -s e_i + c e_j
  const double s = sign * sin_q, c = cos_q;
  Mat3 out;
  out.col(a) = R.col(a);
  out.col(i) = c * R.col(i) + s * R.col(j);
  out.col(j) = c * R.col(j) - s * R.col(i);
  return out;
}

inline Vec6 gravityAcceleration(const Model& model) {
  Vec6 a0;
  a0.head<3>().setZero();
  a0.tail<3>() = -model.gravity;  // gravity as an upward acceleration of the world
  return a0;
}

// Velocities and velocity-product accelerations, after forwardKinematics(q).
void updateVelocities(const Model& model, Data& data, const VecN& qd) {
  for (int i = 0; i < kNv; ++i) {
    const int p = model.bodies[i].parent;
    const Vec6 vj = data.S[i] * qd[i];
    data.v[i] = p < 0 ? vj : Vec6(data.v[p] + vj);
    const Vec6 c = crossMotion(data.v[i], vj);
    data.a_bias[i] = p < 0 ? c : Vec6(data.a_bias[p] + c);
  }
}

// Backward pass of RNEA from data.a (already holding the body accelerations with gravity).
void rneaBackward(const Model& model, Data& data, VecN& out, const VecN* qdd) {
  for (int i = 0; i < kNv; ++i) {
    data.f[i] = applyInertia(data.mass[i], data.h[i], data.I_O[i], data.a[i]) +
                crossForce(data.v[i], applyInertia(data.mass[i], data.h[i], data.I_O[i], data.v[i]));
  }
  for (int i = kNv - 1; i >= 0; --i) {
    out[i] = data.S[i].dot(data.f[i]);
    if (qdd) out[i] += model.armature[i] * (*qdd)[i];
    const int p = model.bodies[i].parent;
    if (p >= 0) data.f[p] += data.f[i];
  }
}

// g from the composite masses and first moments (after composites): the gravity wrench of a subtree is
// linear in its mass and first moment, so g_j = S_j . [h_c,j x a; m_c,j a] with a = -gravity,
// without a second backward pass.
void gravityFromComposites(const Model& model, Data& data) {
  const Vec3 a = -model.gravity;
  for (int j = 0; j < kNv; ++j)
    data.g[j] = data.S[j].head<3>().dot(data.h_c[j].cross(a)) + data.mass_c[j] * data.S[j].tail<3>().dot(a);
}

// Subtree sums of mass and first moment, and of inertia when asked (after worldInertias).
void composites(const Model& model, Data& data, bool inertia) {
  data.mass_c = data.mass;
  data.h_c = data.h;
  if (inertia) data.I_c = data.I_O;
  for (int i = kNv - 1; i > 0; --i) {
    const int p = model.bodies[i].parent;
    data.mass_c[p] += data.mass_c[i];
    data.h_c[p] += data.h_c[i];
    if (inertia) data.I_c[p] += data.I_c[i];
  }
}

// CRBA from the composites.
void compositeInertia(const Model& model, Data& data) {
  composites(model, data, true);
  for (int j = kNv - 1; j >= 0; --j) {
    const Vec6 F = applyInertia(data.mass_c[j], data.h_c[j], data.I_c[j], data.S[j]);
    data.A(j, j) = data.S[j].dot(F) + model.armature[j];
    for (int i = model.bodies[j].parent; i >= 0; i = model.bodies[i].parent) {
      data.A(i, j) = data.A(j, i) = data.S[i].dot(F);
    }
  }
}

// World spatial inertias at the origin, after forwardKinematics(q): mass, h = m c and
// I_O = R I_c R^T + m (|c|^2 I - c c^T) (zero for the massless base x / y bodies).
void worldInertias(const Model& model, Data& data) {
  for (int i = 0; i < kNv; ++i) {
    const Body& b = model.bodies[i];
    const Pose& o = data.oMi[i];
    const double m = b.inertial.mass;
    data.mass[i] = m;
    if (m == 0.0 && b.inertial.inertia.isZero(0.0)) {
      data.h[i].setZero();
      data.I_O[i].setZero();
      continue;
    }
    const Vec3 c = o.act(b.inertial.com);
    data.h[i] = m * c;
    const Mat3 RI = o.R * b.inertial.inertia;
    const double c2 = c.squaredNorm();
    Mat3& I_O = data.I_O[i];
    for (int r = 0; r < 3; ++r)  // symmetric: the lower triangle, mirrored
      for (int k = 0; k <= r; ++k) {
        I_O(r, k) = RI.row(r).dot(o.R.row(k)) + m * ((r == k ? c2 : 0.0) - c[r] * c[k]);
        I_O(k, r) = I_O(r, k);
      }
  }
}

}  // namespace

Data::Data(const Model&) {
  for (int i = 0; i < kNv; ++i) {
    S[i].setZero();
    v[i].setZero();
    a[i].setZero();
    a_bias[i].setZero();
    f[i].setZero();
    mass[i] = mass_c[i] = 0.0;
    h[i].setZero();
    h_c[i].setZero();
    I_O[i].setZero();
    I_c[i].setZero();
  }
}

void forwardKinematics(const Model& model, Data& data, const VecN& q) {
  VecN sin_q, cos_q;  // every coordinate at once (the prismatic ones' are not used)
  sinCos(q, sin_q, cos_q);
  for (int i = 0; i < kNv; ++i) {
    const Body& b = model.bodies[i];
    double sign = 1.0;
    const int a = coordinateAxis(b.axis, sign);
    Pose joint = b.placement;
    if (b.type == JointType::kRevolute) {
      joint.R = rotateAbout(b.placement.R, a, sign, b.axis, q[i], sin_q[i], cos_q[i]);
    } else {
      joint.p = b.placement.p + b.placement.R * (b.axis * q[i]);
    }
    data.oMi[i] = b.parent < 0 ? joint : data.oMi[b.parent] * joint;
    const Pose& o = data.oMi[i];
    const Vec3 axis = a >= 0 ? Vec3(sign * o.R.col(a)) : Vec3(o.R * b.axis);  // world axis
    if (b.type == JointType::kRevolute) {
      data.S[i].head<3>() = axis;
      data.S[i].tail<3>() = o.p.cross(axis);
    } else {
      data.S[i].head<3>().setZero();
      data.S[i].tail<3>() = axis;
    }
  }
}

void forwardKinematics(const Model& model, Data& data, const VecN& q, const VecN& qd) {
  forwardKinematics(model, data, q);
  updateVelocities(model, data, qd);
}

const MatN& crba(const Model& model, Data& data, const VecN& q) {
  forwardKinematics(model, data, q);
  worldInertias(model, data);
  compositeInertia(model, data);
  return data.A;
}

const VecN& rnea(const Model& model, Data& data, const VecN& q, const VecN& qd, const VecN& qdd) {
  forwardKinematics(model, data, q, qd);
  worldInertias(model, data);
  const Vec6 a0 = gravityAcceleration(model);
  for (int i = 0; i < kNv; ++i) {
    const int p = model.bodies[i].parent;
    const Vec6 c = crossMotion(data.v[i], data.S[i] * qd[i]);
    data.a[i] = (p < 0 ? a0 : data.a[p]) + data.S[i] * qdd[i] + c;
  }
  rneaBackward(model, data, data.tau, &qdd);
  return data.tau;
}

const VecN& nonLinearEffects(const Model& model, Data& data, const VecN& q, const VecN& qd) {
  forwardKinematics(model, data, q, qd);
  worldInertias(model, data);
  const Vec6 a0 = gravityAcceleration(model);
  for (int i = 0; i < kNv; ++i) data.a[i] = data.a_bias[i] + a0;
  rneaBackward(model, data, data.b, nullptr);
  return data.b;
}

const VecN& computeGeneralizedGravity(const Model& model, Data& data, const VecN& q) {
  forwardKinematics(model, data, q);
  worldInertias(model, data);
  composites(model, data, false);
  gravityFromComposites(model, data);
  return data.g;
}

void computeAllTerms(const Model& model, Data& data, const VecN& q, const VecN& qd) {
  forwardKinematics(model, data, q, qd);
  worldInertias(model, data);
  const Vec6 a0 = gravityAcceleration(model);
  for (int i = 0; i < kNv; ++i) data.a[i] = data.a_bias[i] + a0;
  rneaBackward(model, data, data.b, nullptr);
  compositeInertia(model, data);
  gravityFromComposites(model, data);
}

Pose framePose(const Model& model, const Data& data, int frame) {
  const Frame& f = model.frames[frame];
  return data.oMi[f.body] * f.placement;
}

Vec6 frameVelocity(const Model& model, const Data& data, int frame) {
  const Frame& f = model.frames[frame];
  const Vec3 p = data.oMi[f.body].act(f.placement.p);
  const Vec6& v = data.v[f.body];
  Vec6 out;
  out.tail<3>() = v.head<3>();
  out.head<3>() = v.tail<3>() + v.head<3>().cross(p);
  return out;
}

void frameJacobian(const Model& model, const Data& data, int frame, Mat6N& J) {
  const Frame& f = model.frames[frame];
  const Vec3 p = data.oMi[f.body].act(f.placement.p);
  J.setZero();
  for (int j = f.body; j >= 0; j = model.bodies[j].parent) {
    const Vec3 w = data.S[j].head<3>();
    J.col(j).head<3>() = data.S[j].tail<3>() + w.cross(p);
    J.col(j).tail<3>() = w;
  }
}

Vec6 frameJdotQd(const Model& model, const Data& data, int frame) {
  const Frame& f = model.frames[frame];
  const Vec3 p = data.oMi[f.body].act(f.placement.p);
  const Vec6& v = data.v[f.body];
  const Vec6& a = data.a_bias[f.body];
  const Vec3 w = v.head<3>();
  const Vec3 vp = v.tail<3>() + w.cross(p);
  Vec6 out;
  out.head<3>() = a.tail<3>() + a.head<3>().cross(p) + w.cross(vp);
  out.tail<3>() = a.head<3>();
  return out;
}

}  // namespace rhid
