#pragma once
#include "talus/core/vec.hpp"

namespace talus {

/// What a wall reports for one particle: overlap > 0 means contact.
template <class Real, int Dim>
struct wall_contact {
    Real overlap;                ///< r - distance from the centre to the wall's surface
    vec<Real, Dim> normal;       ///< unit vector from the wall towards the particle centre
    Real effective_radius;       ///< R* of the contact (the particle radius against a flat face)
};

/// A unit vector when `v` has a length; the fallback otherwise (coincident points get a defined normal).
template <class Real, int Dim>
inline vec<Real, Dim> unit_or(const vec<Real, Dim>& v, Real length, const vec<Real, Dim>& fallback) {
    return length > Real(0) ? vec<Real, Dim>(v / length) : fallback;
}

} // namespace talus
