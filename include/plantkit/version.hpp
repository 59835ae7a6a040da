#pragma once
/// @file
/// Versions of plantkit and of the libraries it was built with.

#include <string>

namespace plantkit {

/// plantkit's version, "MAJOR.MINOR.PATCH".
std::string version();

/// One line for --version: "plantkit 0.1.0 (Eigen 3.4.0, SUNDIALS 6.4.1)".
std::string version_line();

}  // namespace plantkit
