#pragma once
// The state of a run: everything a step advances, as plain data. The stages of the pipeline
// (pipeline.hpp) read and write it; the simulation facade owns one; a checkpoint stores it whole.
// What is not here is the scene's configuration (materials, walls, settings), which no step changes.
#include <cstdint>
#include <limits>
#include <vector>

#include "talus/core/pair_list.hpp"

namespace talus {

template <class Store, class History>
struct run_state {
    /// Every particle field the scene's policies declare.
    Store particles;
    /// Candidate pairs (sorted rows of j > i), and one history entry per pair (empty without history).
    pair_list pairs;
    std::vector<History> pair_history;
    /// Candidate walls per particle (sorted rows of wall ids), and one history entry per candidate.
    pair_list wall_contacts;
    std::vector<History> wall_history;
    std::uint64_t step = 0;
    /// step x time step, in seconds (kept as the product, not summed, so it does not drift).
    double time = 0;
    /// The id the next added particle gets: ids are never reused.
    std::uint64_t next_id = 0;
    /// The smallest particle's Rayleigh time: what the time-step guard checks against.
    double min_rayleigh_time = std::numeric_limits<double>::infinity();
};

} // namespace talus
