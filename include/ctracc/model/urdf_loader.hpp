#pragma once
// Builds a model::Chain from a URDF file (urdfdom), with validation and precise errors.

#include <stdexcept>
#include <string>

#include "ctracc/model/chain.hpp"

namespace ctracc::model {

/// Thrown for every defect of a URDF: the message names the file, the element and the reason,
/// e.g. "arm.urdf: link 'forearm' <inertial>: mass -1 is not positive".
class UrdfError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct UrdfLoadOptions {
  std::string base_link;  ///< empty: the URDF's root link
  std::string
      tip_link;  ///< empty: the single leaf reached through moving joints (error if several)
};

/// Loads the serial chain between base and tip from a URDF file. Throws UrdfError for every
/// defect, including what urdfdom accepts: a file over 16 MiB or that is not UTF-8 XML text,
/// nesting deeper than 64 elements, a number that is not exactly one finite number, a kinematic
/// cycle (docs/MODEL.md lists every check). Safe on hostile input: bounded time and memory, no
/// recursion on the depth of the input (runs on a 64 KiB thread stack). Thread-safe.
Chain load_urdf_file(const std::string& path, const UrdfLoadOptions& options = {});

/// Same, from URDF text; `source_name` is used in messages in place of a file name.
Chain load_urdf_string(const std::string& xml, const std::string& source_name,
                       const UrdfLoadOptions& options = {});

}  // namespace ctracc::model
