#pragma once
// The composed simulation: the run state, the step pipeline and the simulation facade.
#include "talus/pipeline/pipeline.hpp"
#include "talus/pipeline/simulation.hpp"
#include "talus/pipeline/state.hpp"
