#pragma once
// The size of a matrix as an error message writes it ("2x3"), for the control module's option
// and argument checks. Not real-time (it builds a std::string).

#include <Eigen/Core>
#include <string>

namespace ctracc::control {

inline std::string matrix_size_text(const Eigen::MatrixXd& M) {
  return std::to_string(M.rows()) + "x" + std::to_string(M.cols());
}

}  // namespace ctracc::control
