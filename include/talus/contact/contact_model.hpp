#pragma once
// A contact law composed of a normal part and a tangential part. The normal part's result is
// passed to the tangential part as an argument: no shared scratch state, no call-order coupling.
#include <type_traits>

#include "talus/core/concepts.hpp"
#include "talus/core/contact_kinematics.hpp"
#include "talus/core/material.hpp"

namespace talus {

namespace detail {
/// A tangential part may restrict the normal parts it is defined for (`pairs_with<Normal>`).
template <class Normal, class Tangential>
constexpr bool parts_pair() {
    if constexpr (requires { Tangential::template pairs_with<Normal>; }) {
        return Tangential::template pairs_with<Normal>;
    } else {
        return true;
    }
}
} // namespace detail

template <class Normal, class Tangential>
struct contact_model {
    static_assert(normal_part<Normal, double, 3> && normal_part<Normal, float, 2>,
                  "the normal part does not model talus::normal_part (see docs/concepts.md)");
    static_assert(tangential_part<Tangential, double, 3> && tangential_part<Tangential, float, 2>,
                  "the tangential part does not model talus::tangential_part (see docs/concepts.md)");
    static_assert(detail::parts_pair<Normal, Tangential>(),
                  "this tangential part is not defined for this normal part (its pairs_with<Normal> is false): "
                  "mindlin_tangential needs hertz_normal, whose stiffness its damping is derived from");
    using normal_part = Normal;
    using tangential_part = Tangential;

    Normal normal{};
    Tangential tangential{};

    /// A law with friction makes torque, so the scene carries angular velocity and torque.
    static constexpr bool needs_rotation = Tangential::has_friction;

    template <class Real, int Dim>
    using history_type = typename Tangential::template history_type<Real, Dim>;
    template <class Real, int Dim>
    static constexpr bool has_history = !std::is_empty_v<history_type<Real, Dim>>;

    template <class Real>
    struct params {
        typename Normal::template params<Real> normal;
        [[no_unique_address]] typename Tangential::template params<Real> tangential;
    };

    /// Per material pair constants, computed once when the scene is set up.
    template <class Real>
    params<Real> pair_params(const material& a, const material& b, const interaction& c) const {
        c.validate("interaction");
        return {normal.template pair_params<Real>(a, b, c), tangential.template pair_params<Real>(a, b, c)};
    }

    template <class Real, int Dim>
    static contact_force<Real, Dim> evaluate(const params<Real>& p, const contact_kinematics<Real, Dim>& k,
                                             history_type<Real, Dim>& history, Real dt) {
        const Real vn = k.relative_velocity.dot(k.normal);
        const normal_result<Real> n = Normal::evaluate(p.normal, k, vn);
        const vec<Real, Dim> vt = k.relative_velocity - vn * k.normal;
        const vec<Real, Dim> ft = Tangential::evaluate(p.tangential, n, k, vt, history, dt);
        return {n.force * k.normal + ft, ft};
    }

    /// Elastic energy stored in the contact (normal spring plus tangential spring).
    template <class Real, int Dim>
    static Real elastic_energy(const params<Real>& p, const contact_kinematics<Real, Dim>& k,
                               const history_type<Real, Dim>& history) {
        const normal_result<Real> n = Normal::evaluate(p.normal, k, Real(0));
        return Normal::elastic_energy(p.normal, k.effective_radius, k.overlap) +
               Tangential::elastic_energy(p.tangential, n, history);
    }
};

} // namespace talus
