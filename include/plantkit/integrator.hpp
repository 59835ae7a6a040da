#pragma once
/// @file
/// Kept so that code written against plantkit 0.1's header names still builds: the simulation
/// layer's types are in simulation.hpp now.
#include "plantkit/simulation.hpp"
