#include "plantkit/version.hpp"

#include <array>

#include <Eigen/Core>
#include <sundials/sundials_version.h>

namespace plantkit {

std::string version() { return PLANTKIT_VERSION_STRING; }

std::string version_line() {
  std::array<char, 32> sundials{};
  if (SUNDIALSGetVersion(sundials.data(), static_cast<int>(sundials.size())) != 0) sundials[0] = '?';
  return "plantkit " + version() + " (Eigen " + std::to_string(EIGEN_WORLD_VERSION) + "." +
         std::to_string(EIGEN_MAJOR_VERSION) + "." + std::to_string(EIGEN_MINOR_VERSION) +
         ", SUNDIALS " + std::string(sundials.data()) + ")";
}

}  // namespace plantkit
