// plantkit-dc-motor: DC motor driven by its armature voltage (exercise 1.1).
#include "common/plant_app.hpp"
#include "plantkit/plants/dc_motor.hpp"

int main(int argc, char** argv) {
  return plantkit::apps::plant_main<plantkit::DcMotor<>>(
      argc, argv, {"plantkit-dc-motor", "plantkit-dc-motor: DC motor driven by its armature voltage (exercise 1.1)", false});
}
