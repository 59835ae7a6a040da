// plantkit-cart-pendulum: inverted pendulum on a cart (exercises 1.2 and 1.4).
#include "common/plant_app.hpp"
#include "plantkit/plants/cart_pendulum.hpp"

int main(int argc, char** argv) {
  return plantkit::apps::plant_main<plantkit::CartPendulum<>>(
      argc, argv, {"plantkit-cart-pendulum", "plantkit-cart-pendulum: inverted pendulum on a cart (exercises 1.2 and 1.4)", false});
}
