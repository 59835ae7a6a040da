#pragma once
// Hand-written baselines: the models as plain fixed-size Eigen code, and the same simulation
// written directly on the CVODE C API (BDF, dense solver, analytic Jacobian; CVODES, whose CVODE
// part is the same code and which the library links). Nothing from
// plantkit is used here, so that the ratios measure plantkit's overhead. The models' functions
// are always inlined, as plantkit's plants are: otherwise whether the compiler inlines them
// depends on what else the file holds, and the baseline's count moved by up to 4 % with it.

#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

namespace baseline {

// The cart pendulum, M = 1, m = 0.3, l = 0.3, g = 9.81.
struct Cart {
  static constexpr int nx = 4;
  static constexpr double M = 1.0, m = 0.3, l = 0.3, g = 9.81;
  [[gnu::always_inline]] static void f(const double* x, double u, double* xd) {
    const double s = std::sin(x[0]), c = std::cos(x[0]), w2 = x[1] * x[1], D = M + m * s * s;
    xd[0] = x[1];
    xd[1] = ((M + m) * g * s - u * c - m * l * s * c * w2) / (l * D);
    xd[2] = x[3];
    xd[3] = (u + m * l * s * w2 - m * g * s * c) / D;
  }
  [[gnu::always_inline]] static void jac(const double* x, double u, double* J) {  // column-major 4x4
    const double s = std::sin(x[0]), c = std::cos(x[0]), w = x[1], w2 = w * w, c2 = c * c - s * s;
    const double D = M + m * s * s, dD = 2 * m * s * c;
    const double N2 = (M + m) * g * s - u * c - m * l * s * c * w2, N4 = u + m * l * s * w2 - m * g * s * c;
    const double dN2 = (M + m) * g * c + u * s - m * l * c2 * w2, dN4 = m * l * c * w2 - m * g * c2;
    for (int i = 0; i < 16; ++i) J[i] = 0.0;
    J[1] = (dN2 * D - N2 * dD) / (l * D * D);
    J[3] = (dN4 * D - N4 * dD) / (D * D);
    J[4] = 1.0;
    J[5] = -2 * m * s * c * w / D;
    J[7] = 2 * m * l * s * w / D;
    J[14] = 1.0;
  }
};

// The cart pendulum's linearisation by hand (f, the Jacobians, h, C and D), as a call the
// compiler cannot look into (noipa: no inlining, no cloning for a constant input), for the
// call-for-call comparison with plantkit's linearize.
struct HandModel {
  Eigen::Matrix4d A;
  Eigen::Vector4d B, f;
  Eigen::Matrix<double, 2, 4> C;
  Eigen::Vector2d y, D;
};
[[gnu::noipa]] inline void hand_linearize_call(const Eigen::Vector4d& x_in, double u, HandModel& m) {
  const Eigen::Vector4d x = x_in;  // a local copy, which m cannot alias: one sincos for all (as linearize)
  Cart::jac(x.data(), u, m.A.data());
  Cart::f(x.data(), u, m.f.data());
  const double s = std::sin(x(0)), c = std::cos(x(0)), D = Cart::M + Cart::m * s * s;
  m.B = Eigen::Vector4d(0.0, -c / (Cart::l * D), 0.0, 1.0 / D);
  m.C.setZero();
  m.C(0, 0) = m.C(1, 2) = 1.0;
  m.y = Eigen::Vector2d(x(0), x(2));
  m.D.setZero();
}

// The DC motor, J = 0.02, b = 0.05, K = 0.02, R = 1, L = 0.03.
struct Motor {
  static constexpr int nx = 3;
  static constexpr double Jm = 0.02, b = 0.05, K = 0.02, R = 1.0, L = 0.03;
  static constexpr double a22 = -b / Jm, a23 = K / Jm, a32 = -K / L, a33 = -R / L, b3 = 1.0 / L;
  [[gnu::always_inline]] static void f(const double* x, double u, double* xd) {
    xd[0] = x[1];
    xd[1] = a22 * x[1] + a23 * x[2];
    xd[2] = a32 * x[1] + a33 * x[2] + b3 * u;
  }
  [[gnu::always_inline]] static void jac(const double*, double, double* J) {
    const double A[9] = {0, 0, 0, 1, -b / Jm, -K / L, 0, K / Jm, -R / L};  // column-major
    for (int i = 0; i < 9; ++i) J[i] = A[i];
  }
};

// The manipulator, M = 3.52, m = 0.66, l = 1.4, lc = 0.5, B = 0.01, g = 9.81.
struct Arm {
  static constexpr int nx = 2;
  static constexpr double I = 3.52 * 0.5 * 0.5 + 0.66 * 1.4 * 1.4, W = (3.52 * 0.5 + 0.66 * 1.4) * 9.81, B = 0.01;
  static constexpr double inv_I = 1.0 / I, cB = B * inv_I, cW = W * inv_I;
  [[gnu::always_inline]] static void f(const double* x, double u, double* xd) {
    xd[0] = x[1];
    xd[1] = inv_I * u - cB * x[1] - cW * std::cos(x[0]);
  }
  [[gnu::always_inline]] static void jac(const double* x, double, double* J) {
    J[0] = 0.0;
    J[1] = cW * std::sin(x[0]);
    J[2] = 1.0;
    J[3] = -cB;
  }
};

struct RawStats {
  long steps = 0, rhs = 0, jac = 0;
};

// A raw CVODE BDF/dense setup for Model with a constant input, kept for re-initialisation.
template <class Model>
class RawCvode {
 public:
  RawCvode(double rtol, double atol) {
    SUNContext_Create(nullptr, &ctx_);
    y_ = N_VNew_Serial(Model::nx, ctx_);
    A_ = SUNDenseMatrix(Model::nx, Model::nx, ctx_);
    ls_ = SUNLinSol_Dense(y_, A_, ctx_);
    mem_ = CVodeCreate(CV_BDF, ctx_);
    N_VConst(0.0, y_);
    CVodeInit(mem_, rhs, 0.0, y_);
    CVodeSetUserData(mem_, &u_);
    CVodeSStolerances(mem_, rtol, atol);
    CVodeSetLinearSolver(mem_, ls_, A_);
    CVodeSetJacFn(mem_, jac);
    CVodeSetMaxNumSteps(mem_, 100000);
  }
  ~RawCvode() {
    CVodeFree(&mem_);
    SUNLinSolFree(ls_);
    SUNMatDestroy(A_);
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  RawCvode(const RawCvode&) = delete;
  RawCvode& operator=(const RawCvode&) = delete;

  // Integrates from x0 at 0 through `times` (times[0] = 0), storing the states in `out`.
  RawStats run(const double* x0, double u, const std::vector<double>& times, std::vector<double>& out) {
    u_ = u;
    double* y = N_VGetArrayPointer(y_);
    for (int i = 0; i < Model::nx; ++i) y[i] = x0[i];
    CVodeReInit(mem_, times[0], y_);
    out.assign(y, y + Model::nx);
    double t = 0.0;
    for (std::size_t k = 1; k < times.size(); ++k) {
      if (CVode(mem_, times[k], y_, &t, CV_NORMAL) < 0) break;
      out.insert(out.end(), y, y + Model::nx);
    }
    RawStats s;
    CVodeGetNumSteps(mem_, &s.steps);
    CVodeGetNumRhsEvals(mem_, &s.rhs);
    CVodeGetNumJacEvals(mem_, &s.jac);
    return s;
  }

 private:
  static int rhs(sunrealtype, N_Vector y, N_Vector yd, void* user) {
    Model::f(N_VGetArrayPointer(y), *static_cast<double*>(user), N_VGetArrayPointer(yd));
    return 0;
  }
  static int jac(sunrealtype, N_Vector y, N_Vector, SUNMatrix J, void* user, N_Vector, N_Vector, N_Vector) {
    Model::jac(N_VGetArrayPointer(y), *static_cast<double*>(user), SUNDenseMatrix_Data(J));
    return 0;
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  void* mem_ = nullptr;
  double u_ = 0.0;
};

}  // namespace baseline
