#pragma once
// Symplectic (semi-implicit) Euler:
//   x += dt v;  [forces];  v += dt F/m   (and w += dt T/I when the scene rotates).
// Cheaper than velocity Verlet by one half kick per step. Its positions follow the same leapfrog
// as velocity Verlet's (whose forces also see the half-step velocity), so the trajectories agree
// up to rounding; what differs is v, here the half-step velocity: a first-order estimate of the
// velocity at the step, so energies read between steps carry an O(dt) error.
#include "talus/core/fields.hpp"
#include "talus/core/type_list.hpp"

namespace talus {

struct symplectic_euler {
    static constexpr bool supports_rotation = true;

    template <bool Rotating>
    using fields = unite<type_list<field::position, field::velocity, field::force, field::mass>,
                         list_if<Rotating, field::angular_velocity, field::torque, field::inertia>>;

    template <class Store>
    static void pre_force(Store& s, typename Store::real_type dt) {
        auto& x = s.template get<field::position>();
        const auto& v = s.template get<field::velocity>();
        for (std::size_t i = 0; i < s.size(); ++i) x[i] += dt * v[i];
    }

    template <class Store>
    static void post_force(Store& s, typename Store::real_type dt) {
        auto& v = s.template get<field::velocity>();
        const auto& f = s.template get<field::force>();
        const auto& m = s.template get<field::mass>();
        for (std::size_t i = 0; i < s.size(); ++i) v[i] += (dt / m[i]) * f[i];
        if constexpr (Store::template has<field::angular_velocity>) {
            auto& w = s.template get<field::angular_velocity>();
            const auto& t = s.template get<field::torque>();
            const auto& I = s.template get<field::inertia>();
            for (std::size_t i = 0; i < s.size(); ++i) w[i] += (dt / I[i]) * t[i];
        }
    }
};

} // namespace talus
