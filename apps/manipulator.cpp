// plantkit-manipulator: single-link manipulator with a load at the tip (exercises 1.3 and 1.5).
#include "common/plant_app.hpp"
#include "plantkit/plants/manipulator.hpp"

int main(int argc, char** argv) {
  return plantkit::apps::plant_main<plantkit::Manipulator<>>(
      argc, argv, {"plantkit-manipulator", "plantkit-manipulator: single-link manipulator with a load at the tip (exercises 1.3 and 1.5)", true});
}
