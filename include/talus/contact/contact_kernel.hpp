#pragma once
// The force kernels: particle-particle over a pair list and particle-wall over each particle's
// candidate walls. They see the particles through a store_view of their declared access, so they
// can be instantiated against a store that holds nothing else (tests/test_fields.cpp does).
//
// Determinism. Each pair's force is a function of that pair alone, and each history entry belongs
// to one pair; the per-particle sums are made in the order of one thread (see pair_forces), so
// the forces are bit for bit those of one thread whatever the number of threads.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <span>
#include <type_traits>
#include <vector>

#include "talus/core/contact_kinematics.hpp"
#include "talus/core/execution.hpp"
#include "talus/core/field_access.hpp"
#include "talus/core/fields.hpp"
#include "talus/core/pair_list.hpp"
#include "talus/core/type_list.hpp"
#include "talus/core/vec.hpp"
#include "talus/core/wall_contact.hpp"

namespace talus {

template <class Law, class Real, int Dim>
struct contact_kernel {
    static constexpr bool rotating = Law::needs_rotation;
    using history_type = typename Law::template history_type<Real, Dim>;
    static constexpr bool has_history = !std::is_empty_v<history_type>;
    using params_type = typename Law::template params<Real>;
    using vector = vec<Real, Dim>;
    using spin = angular<Real, Dim>;

    /// Both kernels read the kinematics and write the force (and torque, when the law makes it).
    using access = std::conditional_t<
        rotating,
        field_access<reads<field::position, field::velocity, field::radius, field::mass, field::angular_velocity>,
                     writes<field::force, field::torque>>,
        field_access<reads<field::position, field::velocity, field::radius, field::mass>, writes<field::force>>>;
    using fields = typename access::fields;

    /// What one touching pair adds: +force on i, -force on j, and a torque on each.
    struct pair_contribution {
        vector force;
        [[no_unique_address]] std::conditional_t<rotating, spin, no_history> torque_i;
        [[no_unique_address]] std::conditional_t<rotating, spin, no_history> torque_j;
        bool touching;
    };

    /// A pair whose j lies in a later thread's block of particles, evaluated before the scatter.
    struct cross_pair {
        std::uint32_t k;
        std::uint32_t j;
        pair_contribution c;
    };
    /// Scratch of the threaded pair loop, kept between steps: each block's cross pairs.
    struct pair_scratch {
        std::vector<std::vector<cross_pair>> cross;
    };

    /// A history table's entry k, or the shared empty value for a law without history.
    static history_type& entry(std::span<history_type> h, std::size_t k) {
        if constexpr (has_history) {
            return h[k];
        } else {
            static history_type nothing{};
            return nothing;
        }
    }

    /// Adds the forces (and torques) of every touching pair; resets the history of pairs that
    /// do not touch.
    ///
    /// One thread scatters row by row: row i adds +F to i and -F to each j > i. So particle p
    /// receives, in this order, the -F of every row i < p that lists it (in increasing i) and then
    /// the +F of its own row. Several threads keep exactly that order. The particles are cut into
    /// one contiguous block per thread; a pair whose j lies in a later block (a cross pair, few
    /// when the particles are sorted in space) is evaluated first, into a small buffer. Then each
    /// thread adds to its block the -F of the cross pairs from earlier blocks (whose rows all come
    /// before its own, in increasing i) and scatters its own rows as one thread would, taking a
    /// cross pair's +F from the buffer. Every particle gets the same additions in the same order,
    /// so the forces are bit for bit those of one thread, for any number of threads.
    template <class View>
    static void pair_forces(const View& s, const pair_list& pairs, std::span<history_type> history,
                            const params_type& params, Real dt, const execution& ex, pair_scratch& scratch) {
        const std::size_t n = s.size();
        const inputs in(s);
        vector* f = s.template get<field::force>().data();
        [[maybe_unused]] spin* t = nullptr;
        if constexpr (rotating) t = s.template get<field::torque>().data();
        const std::uint32_t* offsets = pairs.offsets.data();
        const std::uint32_t* neighbors = pairs.neighbors.data();
        auto add = [&](std::size_t i, std::uint32_t j, const pair_contribution& c) {
            f[i] += c.force;
            f[j] -= c.force;
            if constexpr (rotating) {
                t[i] += c.torque_i;
                t[j] += c.torque_j;
            }
        };
        const std::size_t blocks = block_count(ex, n);
        if (blocks == 1) {
            for (std::size_t i = 0; i < n; ++i) {
                for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
                    const std::uint32_t j = neighbors[k];
                    const pair_contribution c = evaluate_pair(in, i, j, entry(history, k), params, dt);
                    if (c.touching) add(i, j, c);
                }
            }
            return;
        }
        scratch.cross.resize(blocks);
        parallel_blocks(ex, n, blocks, [&](std::size_t begin, std::size_t end, std::size_t b) {
            std::vector<cross_pair>& cross = scratch.cross[b];
            cross.clear();
            for (std::size_t i = begin; i < end; ++i)
                for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
                    const std::uint32_t j = neighbors[k];
                    if (j >= end) cross.push_back({k, j, evaluate_pair(in, i, j, entry(history, k), params, dt)});
                }
        });
        parallel_blocks(ex, n, blocks, [&](std::size_t begin, std::size_t end, std::size_t b) {
            for (std::size_t earlier = 0; earlier < b; ++earlier)
                for (const cross_pair& e : scratch.cross[earlier]) {
                    if (e.j < begin || e.j >= end || !e.c.touching) continue;
                    f[e.j] -= e.c.force;
                    if constexpr (rotating) t[e.j] += e.c.torque_j;
                }
            const cross_pair* own = scratch.cross[b].data();
            for (std::size_t i = begin; i < end; ++i) {
                for (std::uint32_t k = offsets[i]; k < offsets[i + 1]; ++k) {
                    const std::uint32_t j = neighbors[k];
                    if (j < end) {
                        const pair_contribution c = evaluate_pair(in, i, j, entry(history, k), params, dt);
                        if (c.touching) add(i, j, c);
                    } else {
                        const pair_contribution& c = (own++)->c;
                        if (!c.touching) continue;
                        f[i] += c.force;
                        if constexpr (rotating) t[i] += c.torque_i;
                    }
                }
            }
        });
    }

    /// Adds the forces of each particle's candidate walls (wall_list: row i holds wall ids, sorted)
    /// and resets the history of candidates that do not touch. Walls are static. Each particle is
    /// one thread's: its force, torque and history entries are written by no other.
    template <class View, class Walls>
    static void wall_forces(const View& s, const Walls& walls, const pair_list& wall_list,
                            std::span<history_type> history, const std::vector<params_type>& params, Real dt,
                            const execution& ex) {
        const auto x = s.template get<field::position>();
        const auto v = s.template get<field::velocity>();
        const auto r = s.template get<field::radius>();
        const auto m = s.template get<field::mass>();
        const auto f = s.template get<field::force>();
        parallel_for(ex, s.size(), [&](std::size_t i) {
            for (std::uint32_t k = wall_list.offsets[i]; k < wall_list.offsets[i + 1]; ++k) {
                const std::uint32_t id = wall_list.neighbors[k];
                walls.visit(id, [&](const auto& wall) {
                    const wall_contact<Real, Dim> c = wall.contact(x[i], r[i]);
                    if (!(c.overlap > 0)) {
                        if constexpr (has_history) history[k] = zero_value<history_type>();
                        return;
                    }
                    vector rel = v[i];
                    [[maybe_unused]] Real arm = 0;
                    if constexpr (rotating) {
                        arm = r[i] - c.overlap;
                        rel -= cross(spin(arm * s.template get<field::angular_velocity>()[i]), c.normal);
                    }
                    const contact_kinematics<Real, Dim> kin{c.normal, c.overlap, rel, c.effective_radius, m[i]};
                    const contact_force<Real, Dim> cf = Law::evaluate(params[id], kin, entry(history, k), dt);
                    f[i] += cf.force;
                    if constexpr (rotating)
                        s.template get<field::torque>()[i] += moment(vector(-arm * c.normal), cf.tangential);
                });
            }
        });
    }

    /// Lists, for each particle, the walls within its radius plus `reach` (sorted ids): the
    /// candidates wall_forces visits. With reach = the Verlet skin the list stays valid as long as
    /// the pair list does (a particle that moved less than skin/2 cannot reach a static wall it
    /// was more than a skin from).
    template <class Walls>
    static void list_walls(std::span<const vector> x, std::span<const Real> r, const Walls& walls, Real reach,
                           pair_list& out, const execution& ex, std::vector<std::vector<std::uint32_t>>& scratch) {
        const std::size_t n = x.size();
        if (walls.size() == 0) {
            out.offsets.assign(n + 1, 0);
            out.neighbors.clear();
            return;
        }
        fill_rows(ex, n, out, scratch, [&](std::size_t i, std::vector<std::uint32_t>& row) {
            const std::size_t begin = row.size();
            walls.for_each([&](const auto& wall, std::uint32_t id) {
                if (wall.contact(x[i], r[i] + reach).overlap > 0) row.push_back(id);
            });
            std::sort(row.begin() + static_cast<std::ptrdiff_t>(begin), row.end());
        });
    }

private:
    /// The kinematic fields as raw pointers, taken once per kernel call.
    struct inputs {
        const vector* x;
        const vector* v;
        const Real* r;
        const Real* m;
        [[no_unique_address]] std::conditional_t<rotating, const spin*, no_history> w;
        template <class View>
        explicit inputs(const View& s)
            : x(s.template get<field::position>().data()), v(s.template get<field::velocity>().data()),
              r(s.template get<field::radius>().data()), m(s.template get<field::mass>().data()) {
            if constexpr (rotating) w = s.template get<field::angular_velocity>().data();
        }
    };

    [[gnu::always_inline]] static inline pair_contribution evaluate_pair(const inputs& in, std::size_t i, std::uint32_t j,
                                                                         history_type& history, const params_type& params,
                                                                         Real dt) {
        const vector* x = in.x;
        const vector* v = in.v;
        const Real* r = in.r;
        const Real* m = in.m;
        pair_contribution out;
        const vector d = x[i] - x[j];
        const Real sum = r[i] + r[j];
        const Real dist2 = d.squaredNorm();
        if (dist2 >= sum * sum) {
            if constexpr (has_history) history = zero_value<history_type>();
            out.touching = false;
            return out;
        }
        const Real dist = std::sqrt(dist2);
        const vector normal = dist > Real(0) ? vector(d / dist) : fallback_normal();
        const Real overlap = sum - dist;
        vector rel = v[i] - v[j];
        [[maybe_unused]] Real arm_i = 0, arm_j = 0;
        if constexpr (rotating) {
            const spin* w = in.w;
            arm_i = r[i] - Real(0.5) * overlap;
            arm_j = r[j] - Real(0.5) * overlap;
            rel -= cross(spin(arm_i * w[i] + arm_j * w[j]), normal);
        }
        const contact_kinematics<Real, Dim> kin{normal, overlap, rel, r[i] * r[j] / sum, m[i] * m[j] / (m[i] + m[j])};
        const contact_force<Real, Dim> c = Law::evaluate(params, kin, history, dt);
        out.force = c.force;
        if constexpr (rotating) {
            out.torque_i = moment(vector(-arm_i * normal), c.tangential);
            out.torque_j = moment(vector(-arm_j * normal), c.tangential);
        }
        out.touching = true;
        return out;
    }

    static vector fallback_normal() {
        vector n = vector::Zero();
        n[0] = 1; // coincident centres: separate along x rather than produce NaN
        return n;
    }
};

} // namespace talus
