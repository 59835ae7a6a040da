#pragma once
// What every harness shares: a reader that turns the fuzzer's bytes into the numbers a hostile
// user would type (raw doubles, extreme powers of ten, zeros), and the oracles: a result is
// finite, and only the documented exception types escape.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <stdexcept>
#include <string>
#include <typeinfo>

#include <Eigen/Core>

#include "plantkit/analysis.hpp"
#include "plantkit/matrix_equations.hpp"
#include "plantkit/simulation.hpp"
#include "plantkit/trim.hpp"

namespace fuzz {

/// Bytes in, values out; past the end every value is 0.
class Reader {
 public:
  Reader(const uint8_t* data, size_t size) : p_(data), end_(data + size) {}

  uint8_t byte() { return p_ < end_ ? *p_++ : 0; }
  /// An integer in [lo, hi].
  int integer(int lo, int hi) { return lo + static_cast<int>(byte() % static_cast<unsigned>(hi - lo + 1)); }
  /// A number: raw bits a quarter of the time (Inf, NaN, subnormals included), else zero, small
  /// integers, or m * 10^e with e anywhere in the double range and beyond.
  double number() {
    const uint8_t tag = byte();
    switch (tag % 8) {
      case 0: {
        double v = 0.0;
        uint8_t bits[8];
        for (auto& b : bits) b = byte();
        std::memcpy(&v, bits, sizeof v);
        return v;
      }
      case 1:
        return 0.0;
      case 2:
        return static_cast<double>(static_cast<int8_t>(byte()));
      default: {
        const int mantissa = static_cast<int16_t>(static_cast<uint16_t>(byte() | (byte() << 8)));
        const int exponent = static_cast<int8_t>(byte()) * 330 / 128;  // [-330, 327]
        return mantissa / 1000.0 * std::pow(10.0, exponent);
      }
    }
  }
  /// A plausible physical value: positive, 10^(-12..12) around 1 most of the time, else number().
  double parameter() { return byte() % 4 == 0 ? number() : (1 + byte() % 100) / 10.0 * std::pow(10.0, integer(-12, 12)); }
  std::string text(size_t max) {
    std::string s;
    while (s.size() < max && p_ < end_) s += static_cast<char>(*p_++);
    return s;
  }
  bool done() const { return p_ >= end_; }

 private:
  const uint8_t* p_;
  const uint8_t* end_;
};

/// Reports a broken oracle and aborts, so that libFuzzer saves the input.
[[noreturn]] inline void fail(const std::string& what) {
  std::fprintf(stderr, "fuzz oracle failed: %s\n", what.c_str());
  std::abort();
}

template <class Derived>
void require_finite(const Eigen::DenseBase<Derived>& m, const char* what) {
  if (!m.derived().allFinite()) fail(std::string("not finite: ") + what);
}
inline void require_finite(double v, const char* what) {
  if (!std::isfinite(v)) fail(std::string("not finite: ") + what);
}
inline void require_finite(std::complex<double> v, const char* what) {
  require_finite(v.real(), what);
  require_finite(v.imag(), what);
}

/// Every number of an analysis is finite.
inline void check(const plantkit::Analysis& a) {
  require_finite(a.stability.eigenvalues, "eigenvalues");
  require_finite(a.stability.uncertainty, "eigenvalue uncertainty");
  for (auto z : a.stability.right_half_plane) require_finite(z, "right-half-plane eigenvalue");
  for (const auto& e : a.stability.imaginary_axis) require_finite(e.value, "axis eigenvalue");
  for (const auto* s : {&a.controllability, &a.observability, &a.stabilizability, &a.detectability}) {
    require_finite(s->hidden_modes, "hidden modes");
    if (!s->pbh) fail("no PBH evidence");
    require_finite(s->pbh->smallest_singular_value, "PBH singular value");
    if (s->order < 0 || s->order > s->required) fail("structure order out of range");
  }
  for (const auto& tf : a.transfer_functions) {
    require_finite(tf.num, "numerator");
    require_finite(tf.den, "denominator");
    require_finite(tf.gain, "gain");
    require_finite(tf.zeros, "zeros");
    require_finite(tf.poles, "poles");
    if (tf.dc_gain) require_finite(*tf.dc_gain, "DC gain");
    for (const auto& p : tf.pole_info) {
      if (p.natural_frequency) require_finite(*p.natural_frequency, "natural frequency");
      if (p.damping) require_finite(*p.damping, "damping");
    }
  }
}

/// analyze of `sys` without evidence says what `full` (its analyze with evidence) says, bit for
/// bit, and has no Kalman or PBH figures.
inline void check_same_without_evidence(const plantkit::StateSpace& sys, const plantkit::Analysis& full) {
  const plantkit::Analysis lean = plantkit::analyze(sys, {}, {.evidence = false});
  if (lean.stability.verdict != full.stability.verdict || lean.stability.reason != full.stability.reason ||
      lean.stability.eigenvalues != full.stability.eigenvalues) {
    fail("analyze without evidence: another stability verdict");
  }
  const plantkit::Structure* a[] = {&lean.controllability, &lean.observability, &lean.stabilizability, &lean.detectability};
  const plantkit::Structure* b[] = {&full.controllability, &full.observability, &full.stabilizability, &full.detectability};
  for (int k = 0; k < 4; ++k) {
    if (a[k]->holds != b[k]->holds || a[k]->order != b[k]->order || a[k]->reason != b[k]->reason ||
        a[k]->hidden_modes != b[k]->hidden_modes) {
      fail("analyze without evidence: another structural verdict");
    }
    if (a[k]->kalman || a[k]->pbh) fail("analyze without evidence: evidence computed");
  }
  if (lean.transfer_functions.size() != full.transfer_functions.size()) fail("analyze without evidence: other channels");
  for (std::size_t c = 0; c < full.transfer_functions.size(); ++c) {
    const auto &x = lean.transfer_functions[c], &y = full.transfer_functions[c];
    if (x.num != y.num || x.den != y.den || x.gain != y.gain || x.cancelled != y.cancelled) {
      fail("analyze without evidence: another transfer function");
    }
  }
}

/// A trajectory, returned or partial, is finite and consistent.
inline void check(const plantkit::Trajectory& tr) {
  require_finite(tr.x, "trajectory x");
  require_finite(tr.u, "trajectory u");
  if (tr.x.cols() != static_cast<Eigen::Index>(tr.t.size()) || tr.u.cols() != tr.x.cols()) fail("trajectory sizes");
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    require_finite(tr.t[k], "trajectory t");
    if (k > 0 && !(tr.t[k] > tr.t[k - 1])) fail("trajectory times not increasing");
  }
  for (const auto& e : tr.events) require_finite(e.x, "event state");
}

/// Runs `body`; an exception of a documented type is an answer, anything else breaks the oracle.
/// Documented: std::invalid_argument (bad input), std::domain_error (outside where the result is
/// defined), std::overflow_error (outside the double range), plantkit::TrimError,
/// plantkit::SimulationError (checked: finite partial trajectory and time), and std::runtime_error
/// from LAPACK's iteration limit.
template <class Body>
void documented_errors_only(const Body& body) {
  try {
    body();
  } catch (const plantkit::SimulationError& e) {
    check(e.trajectory());
    require_finite(e.time(), "SimulationError::time");
    if (std::string(e.what()).find('\n') != std::string::npos) fail("multi-line message");
  } catch (const plantkit::ControlError& e) {
    if (std::string(e.what()).find('\n') != std::string::npos) fail("multi-line message");
  } catch (const plantkit::TrimError&) {
  } catch (const std::invalid_argument&) {
  } catch (const std::domain_error&) {
  } catch (const std::overflow_error&) {
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find("did not converge") == std::string::npos) {
      fail(std::string("undocumented runtime_error: ") + e.what());
    }
  } catch (const std::exception& e) {
    fail(std::string("undocumented exception ") + typeid(e).name() + ": " + e.what());
  }
}

}  // namespace fuzz
