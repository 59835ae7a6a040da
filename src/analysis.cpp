#include "plantkit/analysis.hpp"

namespace plantkit {

Analysis analyze(const StateSpace& sys, const Tolerances& tol) {
  return {stability(sys, tol),         controllability(sys, tol), observability(sys, tol),
          stabilizability(sys, tol),   detectability(sys, tol),   transfer_functions(sys, tol),
          balance(sys).scaling};
}

}  // namespace plantkit
