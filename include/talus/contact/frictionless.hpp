#pragma once
// No tangential force: no history, no torque, no rotational state in the scene.
#include "talus/core/contact_kinematics.hpp"
#include "talus/core/material.hpp"

namespace talus {

struct frictionless {
    static constexpr bool has_friction = false;
    template <class Real, int Dim>
    using history_type = no_history;

    template <class Real>
    struct params {};

    template <class Real>
    params<Real> pair_params(const material&, const material&, const interaction&) const {
        return {};
    }

    template <class Real, int Dim>
    static vec<Real, Dim> evaluate(const params<Real>&, const normal_result<Real>&,
                                   const contact_kinematics<Real, Dim>&, const vec<Real, Dim>&,
                                   no_history&, Real) {
        return vec<Real, Dim>::Zero();
    }

    template <class Real>
    static Real elastic_energy(const params<Real>&, const normal_result<Real>&, const no_history&) {
        return Real(0);
    }
};

} // namespace talus
