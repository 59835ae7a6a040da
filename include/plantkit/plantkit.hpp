#pragma once
/// @file
/// Umbrella header: every public plantkit header.

#include "plantkit/analysis.hpp"
#include "plantkit/integrator.hpp"
#include "plantkit/jacobian_check.hpp"
#include "plantkit/linearize.hpp"
#include "plantkit/parameters.hpp"
#include "plantkit/plant.hpp"
#include "plantkit/plants/cart_pendulum.hpp"
#include "plantkit/plants/dc_motor.hpp"
#include "plantkit/plants/manipulator.hpp"
#include "plantkit/simulate.hpp"
#include "plantkit/trim.hpp"
#include "plantkit/version.hpp"
#include "plantkit/linear_model.hpp"
#include "plantkit/structure.hpp"
#include "plantkit/transfer_function.hpp"
