#include "rhid/model/parameters.hpp"

#include <Eigen/Eigenvalues>

#include "rhid/common/json_reader.hpp"
#include "rhid/common/limits.hpp"

namespace rhid {

namespace {
// Upper bounds that only typos exceed (a mass of 1e308 once reached the plant as NaN): a link
// or payload of at most 1000 kg with its CoM within 10 m of its frame, inertias and friction
// torques at most 1e4, gear ratios at most 1e4.
constexpr double kMaxMass = 1e3, kMaxCom = 10.0, kMaxInertia = 1e4, kMaxFriction = 1e4, kMaxGear = 1e4;
constexpr double kMinInertia = 1e-12;

double atMost(JsonObject& o, const std::string& key, double value, double max, const char* what) {
  if (value > max) o.fail(key, what, o.peek(key));
  return value;
}
}  // namespace

LinkInertial readInertial(JsonObject& o) {
  LinkInertial in;
  in.mass = o.within("mass", kMinMass, kMaxMass, "a mass of at least 1e-4 and at most 1000 kg");
  in.com = o.vector<3>("com");
  if (in.com.norm() > kMaxCom) o.fail("com", "a centre of mass within 10 m of the link frame", o.peek("com"));
  // [ixx, iyy, izz, ixy, ixz, iyz] about the CoM, in the link frame.
  const Eigen::Matrix<double, 6, 1> i = o.vector<6>("inertia");
  if (i.cwiseAbs().maxCoeff() > kMaxInertia) o.fail("inertia", "inertia entries of at most 1e4 kg m^2", o.peek("inertia"));
  in.inertia << i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2];
  Eigen::SelfAdjointEigenSolver<Mat3> eig(in.inertia);
  const Vec3 ev = eig.eigenvalues();
  // A physical inertia is positive definite and satisfies the triangle inequalities.
  // Principal moments below kMinInertia (a 0.1 g point 0.1 mm from its axis) would be divided by.
  if (!(ev.minCoeff() >= kMinInertia) || ev[0] + ev[1] < ev[2] * (1.0 - 1e-9))
    o.fail("inertia", "a positive definite inertia [ixx, iyy, izz, ixy, ixz, iyz] with principal moments of at "
                      "least 1e-12 kg m^2, obeying the triangle inequality");
  return in;
}

RobotParameters loadParameters(const std::filesystem::path& file) {
  const nlohmann::json json = readJsonFile(file);
  JsonObject root(json, file.string(), "");
  RobotParameters p;
  p.source_file = file.string();
  p.name = root.string("name");
  if (root.has("description")) root.string("description");

  JsonObject links = root.object("links");
  for (const auto& name : links.keys()) {
    JsonObject l = links.object(name);
    p.links[name] = readInertial(l);
    if (l.has("source")) l.string("source");
    l.finish();
  }
  links.finish();

  JsonObject joints = root.object("joints");
  for (const auto& name : joints.keys()) {
    JsonObject j = joints.object(name);
    JointActuation a;
    a.viscous_friction = atMost(j, "viscous_friction", j.nonNegative("viscous_friction"), kMaxFriction,
                                "a viscous friction >= 0 and at most 1e4");
    a.coulomb_friction = atMost(j, "coulomb_friction", j.nonNegative("coulomb_friction"), kMaxFriction,
                                "a Coulomb friction >= 0 and at most 1e4");
    a.rotor_inertia = atMost(j, "rotor_inertia", j.nonNegative("rotor_inertia"), kMaxInertia,
                             "a rotor inertia >= 0 and at most 1e4 kg m^2");
    a.gear_ratio = atMost(j, "gear_ratio", j.positive("gear_ratio"), kMaxGear, "a gear ratio > 0 and at most 1e4");
    // The plant gives only the arm joints rotor links (docs/sim-world.md); a base rotor would be
    // in the controller's model and not in the plant's.
    if ((name == "base_x" || name == "base_y" || name == "base_yaw") && a.rotor_inertia != 0.0)
      j.fail("rotor_inertia", "0 for a base coordinate (the base moves through its wheels; only arm joints have rotors)",
             j.peek("rotor_inertia"));
    j.finish();
    p.joints[name] = a;
  }
  joints.finish();

  if (!root.has("payload")) root.fail("payload", "a payload object or null");
  if (!root.isNull("payload")) {
    JsonObject pl = root.object("payload");
    Payload payload;
    payload.link = pl.string("link");
    payload.inertial = readInertial(pl);
    pl.finish();
    p.payload = payload;
  } else {
    root.raw("payload");
  }
  root.finish();
  return p;
}

std::filesystem::path resolveParameterFile(const std::filesystem::path& urdf, const std::string& which) {
  if (which == "nominal" || which == "true") {
    return urdf.parent_path() / (urdf.stem().string() + "_" + which + ".json");
  }
  return which;
}

}  // namespace rhid
