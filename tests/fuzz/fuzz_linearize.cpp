// linearize, trim and the whole analysis of every plant, on random parameters and operating
// points. Oracle: finite results, documented exceptions only.

#include <cstddef>
#include <cstdint>

#include "fuzz_common.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"

namespace {

template <class P>
void exercise(fuzz::Reader& in) {
  typename P::Params params;
  for (const auto& info : P::Params::info()) {
    if (in.byte() % 2) params.*info.member = in.parameter();
  }
  typename P::State x0;
  typename P::Input u0;
  for (int i = 0; i < P::nx; ++i) x0(i) = in.byte() % 2 ? in.number() : 0.0;
  for (int i = 0; i < P::nu; ++i) u0(i) = in.byte() % 2 ? in.number() : 0.0;
  const int what = in.byte();
  fuzz::documented_errors_only([&] {
    const P plant(params);
    if (what % 3 == 0) {
      // trim with the whole state held, or with the input held and the state free
      auto spec = plantkit::TrimSpec<P>::hold_state(x0, u0);
      if (what % 2) {
        spec.x_fixed.fill(false);
        spec.u_fixed.fill(true);
      }
      const auto t = plantkit::trim(plant, spec);
      fuzz::require_finite(t.x, "trim x");
      fuzz::require_finite(t.u, "trim u");
      fuzz::require_finite(t.residual_norm, "trim residual");
      x0 = t.x;
      u0 = t.u;
    }
    const auto model = plantkit::linearize(plant, x0, u0);
    fuzz::require_finite(model.A, "A");
    fuzz::require_finite(model.B, "B");
    fuzz::require_finite(model.C, "C");
    fuzz::require_finite(model.D, "D");
    fuzz::require_finite(model.residual, "f(x0, u0)");
    fuzz::check(plantkit::analyze(model));
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Reader in(data, size);
  switch (in.byte() % 3) {
    case 0: exercise<plantkit::DcMotor<>>(in); break;
    case 1: exercise<plantkit::CartPendulum<>>(in); break;
    default: exercise<plantkit::Manipulator<>>(in); break;
  }
  return 0;
}
