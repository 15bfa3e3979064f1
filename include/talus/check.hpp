#pragma once
// The checks a run makes: the time-step guard, the placement check, the float-resolution check,
// the watchdog and rollback. Each is a small class the simulation facade composes; a program that
// drives the pipeline itself calls the ones it wants.
#include "talus/check/placement_check.hpp"
#include "talus/check/resolution_check.hpp"
#include "talus/check/rollback.hpp"
#include "talus/check/time_step_guard.hpp"
#include "talus/check/watchdog.hpp"
