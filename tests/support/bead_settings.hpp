#pragma once
#include "talus/talus.hpp"

namespace talus::testing {

/// Settings for the soft glass beads most tests use (E = 5 MPa, nu = 0.22, rho = 2500 kg/m^3;
/// e = 0.9, mu = 0.4 between beads), with the given time step and, for a search that has one, skin.
template <class Sim>
typename Sim::settings bead_settings(units::time time_step, units::length skin = units::length::from_value(0.0)) {
    using namespace talus::literals;
    typename Sim::settings s;
    s.particle_material = {5.0_MPa, 0.22, 2500.0_kg_per_m3};
    s.particle_particle = {0.9, 0.4};
    s.time_step = time_step;
    if constexpr (requires { s.neighbor_search.skin; }) s.neighbor_search.skin = skin;
    return s;
}

} // namespace talus::testing
