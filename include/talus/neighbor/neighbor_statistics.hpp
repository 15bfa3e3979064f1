#pragma once
// What a neighbour search did during a run: how often it built its list and, for a Verlet list that
// checks the displacements only every few steps, how often that let contacts go unlisted.
#include <cstdint>

namespace talus {

struct neighbor_search_statistics {
    /// Lists built since the search was constructed (structural rebuilds included).
    std::uint64_t builds = 0;
    /// Builds after a displacement check with verlet_list::check_every > 1 found a particle past
    /// skin/2: the list may have missed contacts during the unchecked steps (LAMMPS's term).
    std::uint64_t dangerous_builds = 0;
    /// Pairs found touching at those builds that the replaced list did not hold: contacts that
    /// certainly formed while unlisted and went without force. A lower bound: a contact made and
    /// broken between two checks leaves no trace.
    std::uint64_t missed_contacts = 0;
};

} // namespace talus
