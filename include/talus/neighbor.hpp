#pragma once
#include "talus/neighbor/brute_force.hpp"
#include "talus/neighbor/cell_list.hpp"
#include "talus/neighbor/neighbor_statistics.hpp"
#include "talus/neighbor/verlet_list.hpp"
