#pragma once
// Creating a run folder that a user named (--out): a path that is a file, is empty or cannot be
// created is the user's error, named with the option, not a filesystem exception.

#include <filesystem>
#include <string>
#include <system_error>

#include "rhid/common/error.hpp"

namespace rhid {

inline void createOutputDirectory(const std::filesystem::path& dir, const std::string& option = "--out") {
  if (dir.empty()) throw Error(option + ": expected a directory path, got an empty one");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw Error(option + " " + dir.string() + ": expected a directory that exists or can be created (" +
                (ec ? ec.message() : std::string("it exists and is not a directory")) + ")");
}

}  // namespace rhid
