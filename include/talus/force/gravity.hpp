#pragma once
// Uniform gravity, a body force: F_i += m_i g. A scene without it runs no gravity loop at all.
#include <array>
#include <cmath>

#include "talus/core/error.hpp"
#include "talus/core/execution.hpp"
#include "talus/core/field_access.hpp"
#include "talus/core/fields.hpp"
#include "talus/core/type_list.hpp"
#include "talus/core/units.hpp"

namespace talus {

struct gravity {
    units::acceleration magnitude = units::acceleration::from_value(9.81);
    /// Direction of the pull; all zero means "down the last axis" (-y in 2D, -z in 3D).
    std::array<double, 3> direction{0, 0, 0};

    using access = field_access<reads<field::mass>, writes<field::force>>;

    template <class Real, int Dim>
    vec<Real, Dim> acceleration() const {
        vec<Real, Dim> g = vec<Real, Dim>::Zero();
        double len2 = 0;
        for (int d = 0; d < Dim; ++d) len2 += direction[static_cast<std::size_t>(d)] * direction[static_cast<std::size_t>(d)];
        require(std::isfinite(magnitude.value()) && magnitude.value() >= 0, "gravity.magnitude", magnitude.value(),
                "m/s^2", "finite and >= 0 m/s^2");
        if (len2 == 0) {
            g[Dim - 1] = static_cast<Real>(-magnitude.value());
        } else {
            for (int d = 0; d < Dim; ++d)
                g[d] = static_cast<Real>(magnitude.value() * direction[static_cast<std::size_t>(d)] / std::sqrt(len2));
        }
        return g;
    }

    /// Evaluated once per run: the body_force concept's per-run constant.
    template <class Real, int Dim>
    vec<Real, Dim> prepare() const { return acceleration<Real, Dim>(); }

    template <class View>
    void apply(const View& s, const vec<typename View::real_type, View::dim>& g, const execution& ex) const {
        const auto f = s.template get<field::force>();
        const auto m = s.template get<field::mass>();
        parallel_for(ex, s.size(), [&](std::size_t i) { f[i] += m[i] * g; });
    }
};

} // namespace talus
