#pragma once
// Linear normal spring with a dashpot set from restitution (Cundall & Strack 1979):
//   F = k_n delta - gamma_n v_n,  gamma_n = -2 beta sqrt(k_n m*).
// For this oscillator the restitution equals e exactly.
#include <cmath>

#include "talus/core/contact_kinematics.hpp"
#include "talus/core/material.hpp"

namespace talus {

struct linear_normal {
    units::stiffness stiffness = units::stiffness::from_value(0.0);

    template <class Real>
    struct params {
        Real stiffness;
        Real damping_coefficient; ///< -2 beta
    };

    template <class Real>
    params<Real> pair_params(const material&, const material&, const interaction& c) const {
        require(stiffness.value() > 0.0 && std::isfinite(stiffness.value()), "linear_normal.stiffness",
                stiffness.value(), "N/m", "finite and > 0 N/m");
        return {static_cast<Real>(stiffness.value()), static_cast<Real>(-2.0 * damping_ratio(c.restitution))};
    }

    template <class Real, int Dim>
    static normal_result<Real> evaluate(const params<Real>& p, const contact_kinematics<Real, Dim>& k,
                                        Real normal_speed) {
        const Real scale = std::sqrt(p.stiffness * k.effective_mass);
        const Real damping = p.damping_coefficient * scale;
        return {p.stiffness * k.overlap - damping * normal_speed, p.stiffness,
                std::sqrt(k.effective_radius * k.overlap), scale};
    }

    template <class Real>
    static Real elastic_energy(const params<Real>& p, Real, Real overlap) {
        return Real(0.5) * p.stiffness * overlap * overlap;
    }
};

} // namespace talus
