#pragma once
// The policy families a simulation is composed of, as C++20 concepts. docs/concepts.md
// documents each as a table of associated types, valid expressions and their meaning. Every type
// named here is core vocabulary: this header includes nothing outside core/.
#include <concepts>
#include <span>
#include <vector>

#include "talus/core/contact_kinematics.hpp"
#include "talus/core/execution.hpp"
#include "talus/core/field_access.hpp"
#include "talus/core/material.hpp"
#include "talus/core/pair_list.hpp"
#include "talus/core/particles.hpp"
#include "talus/core/vec.hpp"
#include "talus/core/wall_contact.hpp"

namespace talus {

/// The normal part of a composed contact law (contact_model): per-pair constants, and the normal
/// force with the stiffness and contact radius that the tangential part is handed.
template <class N, class Real, int Dim>
concept normal_part =
    requires { typename N::template params<Real>; } &&
    requires(const N& part, const material& m, const interaction& c, const typename N::template params<Real>& p,
             const contact_kinematics<Real, Dim>& k, Real speed) {
        { part.template pair_params<Real>(m, m, c) } -> std::same_as<typename N::template params<Real>>;
        { N::evaluate(p, k, speed) } -> std::same_as<normal_result<Real>>;
        { N::elastic_energy(p, speed, speed) } -> std::convertible_to<Real>;
    };

/// The tangential part of a composed contact law: whether it makes friction (and so torque), its
/// history per contact (empty without one), and the tangential force from the normal part's result.
template <class T, class Real, int Dim>
concept tangential_part =
    requires {
        { T::has_friction } -> std::convertible_to<bool>;
        typename T::template params<Real>;
        typename T::template history_type<Real, Dim>;
    } &&
    std::copyable<typename T::template history_type<Real, Dim>> &&
    requires(const T& part, const material& m, const interaction& c, const typename T::template params<Real>& p,
             const normal_result<Real>& n, const contact_kinematics<Real, Dim>& k, const vec<Real, Dim>& vt,
             typename T::template history_type<Real, Dim>& h, Real dt) {
        { part.template pair_params<Real>(m, m, c) } -> std::same_as<typename T::template params<Real>>;
        { T::evaluate(p, n, k, vt, h, dt) } -> std::same_as<vec<Real, Dim>>;
        { T::elastic_energy(p, n, h) } -> std::convertible_to<Real>;
    };

/// A contact law: per-material-pair constants, a history per contact (possibly empty), and a pure
/// function from contact kinematics to force.
template <class L, class Real, int Dim>
concept contact_law =
    requires {
        { L::needs_rotation } -> std::convertible_to<bool>;
        typename L::template params<Real>;
        typename L::template history_type<Real, Dim>;
    } &&
    std::copyable<typename L::template history_type<Real, Dim>> &&
    requires(const L& law, const material& m, const interaction& c, const typename L::template params<Real>& p,
             const contact_kinematics<Real, Dim>& k, typename L::template history_type<Real, Dim>& h, Real dt) {
        { law.template pair_params<Real>(m, m, c) } -> std::same_as<typename L::template params<Real>>;
        { L::evaluate(p, k, h, dt) } -> std::same_as<contact_force<Real, Dim>>;
        { L::elastic_energy(p, k, h) } -> std::convertible_to<Real>;
    };

/// A neighbour search: an engine, built from the descriptor, that decides when its candidate pair
/// list is stale and rebuilds it.
template <class N, class Real, int Dim>
concept neighbor_search =
    requires { typename N::template engine<Real, Dim>; } &&
    std::constructible_from<typename N::template engine<Real, Dim>, const N&> &&
    requires(typename N::template engine<Real, Dim>& e, std::span<const vec<Real, Dim>> x, std::span<const Real> r,
             pair_list& out, const execution& ex) {
        { e.needs_rebuild(x, ex) } -> std::convertible_to<bool>;
        e.build(x, r, out, ex);
    };

/// A search usable inside verlet_list: it can build a list with a skin.
template <class N, class Real, int Dim>
concept skinned_pair_builder =
    requires(typename N::template engine<Real, Dim>& e, std::span<const vec<Real, Dim>> x, std::span<const Real> r,
             Real skin, pair_list& out, const execution& ex) { e.build_with_skin(x, r, skin, out, ex); };

namespace detail {
template <class Access, class Real, int Dim>
using view_for = store_view<particle_store<Real, Dim, typename Access::fields>, Access>;
}

/// A time integrator: the part of a step before the force evaluation and the part after, each
/// with its declared field access.
template <class I, class Real, int Dim, bool Rotating>
concept integrator =
    requires {
        { I::supports_rotation } -> std::convertible_to<bool>;
        typename I::template pre_force_access<Rotating>;
        typename I::template post_force_access<Rotating>;
    } &&
    requires(detail::view_for<typename I::template pre_force_access<Rotating>, Real, Dim> before,
             detail::view_for<typename I::template post_force_access<Rotating>, Real, Dim> after, Real dt,
             const execution& ex) {
        I::pre_force(before, dt, ex);
        I::post_force(after, dt, ex);
    };

/// A wall shape: reports overlap, normal and contact radius for a particle centre and radius.
template <class W, class Real, int Dim>
concept boundary = std::copyable<W> && requires(const W& w, const vec<Real, Dim>& x, Real r) {
    { w.contact(x, r) } -> std::same_as<wall_contact<Real, Dim>>;
};

/// A body force: a per-run constant (prepare) and a loop over the particles (apply), with its
/// declared field access.
template <class B, class Real, int Dim>
concept body_force = requires(const B& b) {
    typename B::access;
    b.template prepare<Real, Dim>();
} && requires(const B& b, detail::view_for<typename B::access, Real, Dim> s, const execution& ex) {
    b.apply(s, b.template prepare<Real, Dim>(), ex);
};

} // namespace talus
