#pragma once
// Parsing a robot description with urdfdom, strictly: what urdfdom logs as an error is an error.

#include <string>
#include <urdf_model/model.h>

#include "rhid/common/error.hpp"

namespace rhid {

// An error of the robot description itself (unreadable, not valid URDF, not the project's
// robot class, a number out of range), as opposed to one of the parameter set applied to it.
class UrdfError : public Error {
 public:
  using Error::Error;
};

// The parsed description. urdfdom logs some errors and goes on without the element (an
// <inertial> with mass="nan" leaves the link without its mass); any error it logs, or a
// description it cannot parse, throws a UrdfError naming the file with urdfdom's messages on the
// same line. urdfdom's warnings still reach console_bridge's handler.
urdf::ModelInterfaceSharedPtr parseUrdfFile(const std::string& file);

}  // namespace rhid
