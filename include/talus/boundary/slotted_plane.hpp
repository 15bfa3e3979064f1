#pragma once
// A floor with a rectangular outlet: the solid is the half-space below `level` (along +axis)
// minus the prism above and below the slot. While the outlet is closed it is a plain floor.
// Particles over the slot touch its rim, the nearest point of the solid, so they roll off the
// edge instead of seeing a step in the force.
#include <array>
#include <cmath>
#include <limits>

#include "talus/boundary/plane.hpp"
#include "talus/core/wall_contact.hpp"
#include "talus/core/error.hpp"
#include "talus/core/units.hpp"

namespace talus {

template <class Real, int Dim>
struct slotted_plane {
    int axis = Dim - 1;          ///< the floor's normal is +e_axis
    Real level = 0;              ///< the floor's coordinate along axis
    vec<Real, Dim> slot_centre;  ///< centre of the outlet (the axis component is ignored)
    vec<Real, Dim> slot_half_width; ///< half sizes across the outlet (infinity: spans everything)
    bool open = false;

    /// A floor at `level` along `axis` with an outlet of `width` along `across`, centred at
    /// `centre`, spanning the whole floor in the remaining direction (3D).
    static slotted_plane with_slot(int axis, units::length level, int across, units::length centre,
                                   units::length width, bool open = false) {
        require(axis >= 0 && axis < Dim, "slotted_plane.axis", axis, "", "0 <= axis < Dim");
        require(across >= 0 && across < Dim && across != axis, "slotted_plane.across", across, "",
                "an axis in the floor's plane");
        require(width.value() > 0 && std::isfinite(width.value()), "slotted_plane.width", width.value(), "m",
                "finite and > 0 m");
        slotted_plane s;
        s.axis = axis;
        s.level = static_cast<Real>(level.value());
        s.slot_centre = vec<Real, Dim>::Zero();
        s.slot_centre[across] = static_cast<Real>(centre.value());
        s.slot_half_width = vec<Real, Dim>::Constant(std::numeric_limits<Real>::infinity());
        s.slot_half_width[axis] = 0;
        s.slot_half_width[across] = static_cast<Real>(0.5 * width.value());
        s.open = open;
        return s;
    }

    bool over_slot(const vec<Real, Dim>& x) const {
        for (int d = 0; d < Dim; ++d) {
            if (d != axis && !(std::abs(x[d] - slot_centre[d]) < slot_half_width[d])) return false;
        }
        return true;
    }

    wall_contact<Real, Dim> contact(const vec<Real, Dim>& x, Real r) const {
        vec<Real, Dim> up = vec<Real, Dim>::Zero();
        up[axis] = 1;
        const Real height = x[axis] - level;
        if (!open || !over_slot(x)) return {r - height, up, r};
        // Over the open slot: the nearest solid point lies on the slot's nearest side face,
        // at the height of the centre if it is below the floor, else on the rim.
        int side = -1;
        Real gap = std::numeric_limits<Real>::infinity();
        for (int d = 0; d < Dim; ++d) {
            if (d == axis) continue;
            const Real g = slot_half_width[d] - std::abs(x[d] - slot_centre[d]);
            if (g < gap) {
                gap = g;
                side = d;
            }
        }
        vec<Real, Dim> away = vec<Real, Dim>::Zero();
        away[side] = x[side] >= slot_centre[side] ? -gap : gap; // from the side face towards the centre
        if (height > 0) away[axis] = height;
        const Real distance = away.norm();
        return {r - distance, unit_or<Real, Dim>(away, distance, up), r};
    }
};

} // namespace talus
