#pragma once
// Parsing a robot description with urdfdom, strictly: what urdfdom logs as an error is an error.

#include <string>
#include <urdf_model/model.h>

namespace rhid {

// The parsed description. urdfdom logs some errors and goes on without the element (an
// <inertial> with mass="nan" leaves the link without its mass); any error it logs, or a
// description it cannot parse, throws an Error naming the file with urdfdom's messages on the
// same line. urdfdom's warnings still reach console_bridge's handler.
urdf::ModelInterfaceSharedPtr parseUrdfFile(const std::string& file);

}  // namespace rhid
