#pragma once
// A DEM simulation composed from policies:
//   simulation<dim<D>, Real, ContactLaw, NeighborSearch, Integrator, boundary_set<Walls...>, BodyForces...>
// The particle store holds exactly the union of the fields these policies declare; the contact
// history table exists only if the law keeps history; each body force is one loop, and a scene
// without body forces runs none.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "talus/boundary/boundary_set.hpp"
#include "talus/contact/contact_kernel.hpp"
#include "talus/contact/contact_kinematics.hpp"
#include "talus/contact/pair_history.hpp"
#include "talus/core/concepts.hpp"
#include "talus/core/error.hpp"
#include "talus/core/fields.hpp"
#include "talus/core/material.hpp"
#include "talus/core/particles.hpp"
#include "talus/core/time_step.hpp"
#include "talus/core/type_list.hpp"
#include "talus/core/units.hpp"
#include "talus/core/vec.hpp"
#include "talus/neighbor/neighbor_statistics.hpp"
#include "talus/neighbor/pair_list.hpp"

namespace talus {

template <class Dim, class Real, class Law, class Neighbor, class Integrator, class Boundaries, class... BodyForces>
class simulation;

template <int D, class Real, class Law, class Neighbor, class Integrator, template <class, int> class... Walls,
          class... BodyForces>
class simulation<dim<D>, Real, Law, Neighbor, Integrator, boundary_set<Walls...>, BodyForces...> {
    static_assert(valid_real<Real>, "Real must be float or double");
    static_assert(contact_law<Law, Real, D>,
                  "the contact law does not model talus::contact_law (see docs/concepts.md)");
    static_assert(neighbor_search<Neighbor, Real, D>,
                  "the neighbour search does not model talus::neighbor_search (see docs/concepts.md)");
    static_assert(integrator<Integrator, Real, D, Law::needs_rotation>,
                  "the integrator does not model talus::integrator (see docs/concepts.md)");
    static_assert(!Law::needs_rotation || Integrator::supports_rotation,
                  "the contact law applies torque but the integrator has no rotational state");
    static_assert((boundary<Walls<Real, D>, Real, D> && ...),
                  "a wall shape of the boundary_set does not model talus::boundary (see docs/concepts.md)");
    static_assert((body_force<BodyForces, Real, D> && ...),
                  "a body force does not model talus::body_force (see docs/concepts.md)");

public:
    using real_type = Real;
    static constexpr int dimension = D;
    static constexpr bool rotating = Law::needs_rotation;
    using law_type = Law;
    using history_type = typename Law::template history_type<Real, D>;
    static constexpr bool has_history = !std::is_empty_v<history_type>;
    using vector = vec<Real, D>;
    using spin = angular<Real, D>;
    using walls_type = typename boundary_set<Walls...>::template bound<Real, D>;
    using kernel = contact_kernel<Law, Real, D>;
    using fields = unite<type_list<field::id>, typename kernel::fields, typename Integrator::template fields<rotating>,
                         typename BodyForces::fields...>;
    using store_type = particle_store<Real, D, fields>;
    using neighbor_engine = typename Neighbor::template engine<Real, D>;

    /// An axis-aligned box the particles must stay in (see settings::domain).
    struct domain_box {
        units::length_vector<D> lower;
        units::length_vector<D> upper;
    };

    /// Everything a scene states once. Physical values carry units. docs/robustness.md describes
    /// the checks below and what each costs.
    struct settings {
        material particle_material;
        interaction particle_particle;
        units::time time_step = units::time::from_value(0.0);
        /// The run refuses a time step above this fraction of the smallest particle's Rayleigh time.
        double max_rayleigh_fraction = 0.5;
        Law contact_law{};
        Neighbor neighbor_search{};
        /// Placement check, before the first step and, for spheres added later, before the next
        /// one: two spheres may overlap by at most this fraction of the smaller radius, a sphere
        /// and a wall by at most this fraction of the sphere's radius (a sphere whose centre lies
        /// beyond a wall overlaps it by more than its radius). Infinity switches the check off.
        double initial_overlap_tolerance = 0.05;
        /// The watchdog: after every step, every position, velocity and angular velocity must be
        /// finite and inside `domain`, and (if max_step_fraction is finite) no sphere may be fast
        /// enough to travel more than max_step_fraction of its radius in one step. One O(N) pass.
        bool watchdog = true;
        /// The box the particles must stay in; none: positions need only be finite.
        std::optional<domain_box> domain{};
        /// |v| dt <= max_step_fraction * r for every sphere: a faster one can pass through another
        /// in a few steps (tunnel). Off (infinity) by default, as planes stop any speed; 0.5 is
        /// a good value for scenes with fast particle-particle impacts.
        double max_step_fraction = std::numeric_limits<double>::infinity();
        /// Positions must resolve this fraction of the smallest radius: max|x_d| * epsilon(Real)
        /// <= fraction * r_min, checked at every neighbour rebuild (float far from the origin).
        double position_resolution_fraction = 0.01;
        /// Called when a step fails (the watchdog, a neighbour search), with the simulation
        /// restored to its state before that step, before the simulation_error is thrown: the
        /// place to write the last good state. Setting it makes every step keep a copy of the state.
        std::function<void(const simulation&, const simulation_error&)> on_failure{};
    };

    using wall_history_rows = std::vector<std::vector<history_type>>;

    /// The whole dynamic state of a run, as snapshot_state() takes it and restore_state() puts it
    /// back: every particle field, the pair list in use with the contact history aligned to it,
    /// the per-wall history ([wall][particle]), the step, the time and the next id. The walls,
    /// materials and settings are the scene's configuration and are not part of it.
    struct state {
        store_type particles;
        pair_list pairs;
        std::vector<history_type> pair_history;  ///< one per entry of pairs.neighbors; empty without history
        wall_history_rows wall_history;          ///< [wall][particle]; empty without history
        std::uint64_t step = 0;
        double time = 0;
        std::uint64_t next_id = 0;
        double min_rayleigh_time = std::numeric_limits<double>::infinity();
    };

    /// Initial state of one sphere (in 2D: a disc carrying the mass and inertia of a sphere).
    struct sphere {
        units::length_vector<D> position;
        units::length radius;
        units::velocity_vector<D> velocity{};
        std::conditional_t<D == 2, units::angular_velocity, std::array<units::angular_velocity, 3>> angular_velocity{};
        /// Defaults to the particle material's density.
        std::optional<units::mass_density> density{};
    };

    explicit simulation(const settings& s, BodyForces... body_forces)
        : settings_(s), neighbor_(s.neighbor_search), body_forces_(body_forces...),
          body_constants_(body_forces.template prepare<Real, D>()...) {
        settings_.particle_material.validate("particle_material", true);
        settings_.particle_particle.validate("particle_particle");
        const double dt = s.time_step.value();
        require(dt > 0 && std::isfinite(dt), "time_step", dt, "s", "finite and > 0 s");
        require(s.max_rayleigh_fraction > 0 && s.max_rayleigh_fraction <= 1, "max_rayleigh_fraction",
                s.max_rayleigh_fraction, "", "0 < fraction <= 1");
        require(s.initial_overlap_tolerance >= 0, "initial_overlap_tolerance", s.initial_overlap_tolerance, "",
                ">= 0 (a fraction of the radius; infinity: no check)");
        require(s.max_step_fraction > 0, "max_step_fraction", s.max_step_fraction, "",
                "> 0 (a fraction of the radius; infinity: no check)");
        require(s.position_resolution_fraction > 0, "position_resolution_fraction", s.position_resolution_fraction,
                "", "> 0 (a fraction of the smallest radius; infinity: no check)");
        dt_ = static_cast<Real>(dt);
        lower_ = vector::Constant(-std::numeric_limits<Real>::max());
        upper_ = vector::Constant(std::numeric_limits<Real>::max());
        if (s.domain) {
            for (int d = 0; d < D; ++d) {
                const auto k = static_cast<std::size_t>(d);
                const double lo = s.domain->lower[k].value(), hi = s.domain->upper[k].value();
                require(std::isfinite(lo), "domain.lower[" + std::to_string(d) + "]", lo, "m", "finite");
                require(hi > lo && std::isfinite(hi), "domain.upper[" + std::to_string(d) + "]", hi, "m",
                        "finite and > domain.lower[" + std::to_string(d) + "] = " + detail::to_text(lo) + " m");
                lower_[d] = static_cast<Real>(lo);
                upper_[d] = static_cast<Real>(hi);
            }
        }
        const double reach = s.max_step_fraction / dt;
        speed_per_radius2_ = static_cast<Real>(std::min(reach * reach, static_cast<double>(std::numeric_limits<Real>::max())));
        pp_params_ = settings_.contact_law.template pair_params<Real>(settings_.particle_material,
                                                                      settings_.particle_material,
                                                                      settings_.particle_particle);
    }

    // ---- building the scene -------------------------------------------------------------------

    /// Adds one sphere and returns its index. Its density sets its mass (4/3 pi r^3 rho) and inertia (2/5 m r^2).
    std::size_t add_sphere(const sphere& p) {
        const double r = p.radius.value();
        require(r > 0 && std::isfinite(r), "sphere.radius", r, "m", "finite and > 0 m");
        const units::mass_density rho = p.density.value_or(settings_.particle_material.density);
        require(rho.value() > 0 && std::isfinite(rho.value()), "sphere.density", rho.value(), "kg/m^3",
                "finite and > 0 kg/m^3");
        for (std::size_t d = 0; d < D; ++d) {
            require(std::isfinite(p.position[d].value()), "sphere.position[" + std::to_string(d) + "]",
                    p.position[d].value(), "m", "finite");
            require(std::isfinite(p.velocity[d].value()), "sphere.velocity[" + std::to_string(d) + "]",
                    p.velocity[d].value(), "m/s", "finite");
        }
        const double m = 4.0 / 3.0 * std::numbers::pi * r * r * r * rho.value();
        const std::size_t i = store_.push_back_zero();
        store_.template get<field::id>()[i] = next_id_++;
        store_.template get<field::radius>()[i] = static_cast<Real>(r);
        store_.template get<field::mass>()[i] = static_cast<Real>(m);
        for (int d = 0; d < D; ++d) {
            store_.template get<field::position>()[i][d] = static_cast<Real>(p.position[static_cast<std::size_t>(d)].value());
            store_.template get<field::velocity>()[i][d] = static_cast<Real>(p.velocity[static_cast<std::size_t>(d)].value());
        }
        if constexpr (rotating) {
            store_.template get<field::inertia>()[i] = static_cast<Real>(0.4 * m * r * r);
            if constexpr (D == 2) {
                store_.template get<field::angular_velocity>()[i] = static_cast<Real>(p.angular_velocity.value());
            } else {
                for (int d = 0; d < 3; ++d)
                    store_.template get<field::angular_velocity>()[i][d] =
                        static_cast<Real>(p.angular_velocity[static_cast<std::size_t>(d)].value());
            }
        }
        if constexpr (has_history) {
            for (auto& h : wall_history_) h.push_back(zero_value<history_type>());
        }
        const double t_r = rayleigh_time(p.radius, rho, settings_.particle_material).value();
        if (t_r < min_rayleigh_time_) min_rayleigh_time_ = t_r;
        min_radius_ = std::min(min_radius_, static_cast<Real>(r));
        structure_changed();
        return i;
    }

    /// Adds a wall of one of the boundary_set's shapes, with its own material and interaction.
    template <class Wall>
    std::uint32_t add_wall(const Wall& w, const material& wall_material, const interaction& particle_wall) {
        const std::string who = "wall " + std::to_string(walls_.size());
        wall_material.validate(who + " material", false);
        particle_wall.validate(who + " interaction");
        const std::uint32_t id = walls_.add(w);
        wall_params_.push_back(settings_.contact_law.template pair_params<Real>(settings_.particle_material,
                                                                                wall_material, particle_wall));
        if constexpr (has_history) wall_history_.emplace_back(store_.size(), zero_value<history_type>());
        forces_current_ = false;
        return id;
    }

    /// Removes the particles for which pred(index) is true; returns how many were removed. The
    /// surviving particles keep their order and their contact history.
    template <class Pred>
    std::size_t remove_if(Pred&& pred) {
        std::vector<char> keep(store_.size());
        std::size_t removed = 0;
        for (std::size_t i = 0; i < store_.size(); ++i) {
            keep[i] = !pred(i);
            removed += !keep[i];
        }
        if (removed == 0) return 0;
        std::size_t checked = 0;
        for (std::size_t i = 0; i < unchecked_from_; ++i) checked += keep[i] != 0;
        unchecked_from_ = checked;
        const std::vector<std::uint32_t> map = store_.compact(keep);
        update_min_radius();
        if constexpr (has_history) {
            for (auto& h : wall_history_) {
                std::size_t next = 0;
                for (std::size_t i = 0; i < keep.size(); ++i)
                    if (keep[i]) h[next++] = h[i];
                h.resize(next);
            }
        }
        rebuild_neighbors(map);
        // The forces were compacted with the particles and stay those of the last step: removing
        // a particle between steps does not change what acted on the others during that step.
        return removed;
    }

    // ---- running ------------------------------------------------------------------------------

    /// One time step. Throws invalid_parameter for a scene that must not run (time step, placement)
    /// and simulation_error when the step fails (the watchdog, the neighbour search); see
    /// settings::on_failure for the state the simulation is left in.
    void step() {
        if (!checked_) check_time_step();
        if (settings_.on_failure) snapshot_state(last_good_);
        const std::uint64_t this_step = step_ + 1;
        std::optional<std::string> problem;
        try {
            if (!forces_current_) {
                update_neighbors();
                refresh_forces();
            }
            if (unchecked_from_ < store_.size()) check_placement();
            Integrator::pre_force(store_, dt_);
            update_neighbors();
            compute_forces(dt_);
            Integrator::post_force(store_, dt_);
            ++step_;
            time_ = static_cast<double>(step_) * static_cast<double>(dt_);
        } catch (const simulation_error& e) {
            problem = e.what();
        }
        if (!problem && settings_.watchdog) problem = watch();
        if (problem) fail(this_step, *problem);
    }

    void run_steps(std::uint64_t n) {
        for (std::uint64_t k = 0; k < n; ++k) step();
    }

    /// Runs for a duration (rounded to whole steps).
    void run_for(units::time duration) {
        const double t = duration.value();
        require(t >= 0 && std::isfinite(t), "duration", t, "s", "finite and >= 0 s");
        run_steps(static_cast<std::uint64_t>(std::llround(t / static_cast<double>(dt_))));
    }

    // ---- observing ----------------------------------------------------------------------------

    std::size_t particle_count() const { return store_.size(); }
    std::uint64_t step_count() const { return step_; }
    units::time time() const { return units::time::from_value(time_); }
    units::time time_step() const { return units::time::from_value(static_cast<double>(dt_)); }
    /// The Rayleigh time of the most restrictive particle (infinite with no particles).
    units::time min_rayleigh_time() const { return units::time::from_value(min_rayleigh_time_); }

    const store_type& particles() const { return store_; }
    /// Direct access to the state. After changing positions or radii call structure_changed().
    store_type& particles() { return store_; }
    walls_type& walls() { return walls_; }
    const walls_type& walls() const { return walls_; }
    const pair_list& pairs() const { return pairs_; }
    const pair_history<history_type>& history() const { return history_; }
    const settings& config() const { return settings_; }
    /// How often the neighbour search built its list since the simulation was constructed and, for
    /// a search that reports them (verlet_list), its dangerous builds and missed contacts (zero for
    /// the others, which rebuild every step and cannot miss a contact).
    neighbor_search_statistics neighbor_statistics() const {
        if constexpr (requires(const neighbor_engine& e) {
                          { e.statistics() } -> std::same_as<neighbor_search_statistics>;
                      }) {
            return neighbor_.statistics();
        } else {
            return {neighbor_builds_, 0, 0};
        }
    }

    // ---- saving and restoring the state (checkpoints: talus/io/checkpoint.hpp) -----------------

    /// A copy of the whole dynamic state.
    state snapshot_state() const {
        state s;
        snapshot_state(s);
        return s;
    }
    /// The same into `out`, reusing its storage (cheap enough to do every step).
    void snapshot_state(state& out) const {
        out.particles = store_;
        out.pairs = pairs_;
        if constexpr (has_history) {
            out.pair_history = history_.values();
            out.wall_history = wall_history_;
        } else {
            out.pair_history.clear();
            out.wall_history.clear();
        }
        out.step = step_;
        out.time = time_;
        out.next_id = next_id_;
        out.min_rayleigh_time = min_rayleigh_time_;
    }

    /// Puts a state back, after checking that it fits this scene (every field one value per
    /// particle, a well-formed pair list, history aligned with it, one history row per wall, finite
    /// values, positive radii, masses and inertias, unique ids below next_id); throws
    /// invalid_parameter naming what does not fit and leaves the simulation unchanged.
    /// The run continues bit for bit as the one the state was taken from: the stored forces are
    /// those the next step starts from, and the pair list is rebuilt before the next force
    /// evaluation. A rebuilt list holds every touching pair, in the same (sorted) order as any
    /// other valid list, pairs that do not touch add nothing to any sum, and their history is zero
    /// in both; so the sums, and the run, are the same (tests/io/test_checkpoint.cpp).
    void restore_state(state s) {
        validate_state(s);
        assign_state(std::move(s));
    }

    /// Tells the simulation that particles moved or changed outside step(): neighbours and forces are redone.
    void structure_changed() {
        must_rebuild_ = true;
        forces_current_ = false;
        checked_ = false;
    }

    units::length_vector<D> position(std::size_t i) const { return as_lengths(store_.template get<field::position>()[i]); }
    units::velocity_vector<D> velocity(std::size_t i) const {
        units::velocity_vector<D> v;
        for (std::size_t d = 0; d < D; ++d)
            v[d] = units::velocity::from_value(static_cast<double>(store_.template get<field::velocity>()[i][static_cast<int>(d)]));
        return v;
    }

    /// Translational plus rotational kinetic energy.
    units::energy kinetic_energy() const {
        const auto& v = store_.template get<field::velocity>();
        const auto& m = store_.template get<field::mass>();
        double e = 0;
        for (std::size_t i = 0; i < store_.size(); ++i) e += 0.5 * static_cast<double>(m[i]) * static_cast<double>(v[i].squaredNorm());
        if constexpr (rotating) {
            const auto& w = store_.template get<field::angular_velocity>();
            const auto& I = store_.template get<field::inertia>();
            for (std::size_t i = 0; i < store_.size(); ++i)
                e += 0.5 * static_cast<double>(I[i]) * static_cast<double>(squared_norm(w[i]));
        }
        return units::energy::from_value(e);
    }

    /// Elastic energy stored in all particle-particle and particle-wall contacts.
    units::energy elastic_energy() const {
        if (!must_rebuild_) {
            return units::energy::from_value(
                kernel::elastic_energy(store_, pairs_, history_, pp_params_, walls_, wall_params_, wall_history_));
        }
        // The pair list predates a change made outside step() (spheres added, moved by hand) and may
        // not even have a row per sphere: list the contacts afresh, carrying the listed pairs' history over.
        typename Neighbor::template engine<Real, D> search(settings_.neighbor_search);
        pair_list fresh;
        search.build(store_.template get<field::position>(), store_.template get<field::radius>(), fresh);
        pair_history<history_type> history = history_;
        history.remap(pairs_, fresh);
        return units::energy::from_value(
            kernel::elastic_energy(store_, fresh, history, pp_params_, walls_, wall_params_, wall_history_));
    }

    /// Total linear momentum.
    std::array<units::momentum, D> momentum() const {
        const auto& v = store_.template get<field::velocity>();
        const auto& m = store_.template get<field::mass>();
        std::array<double, D> p{};
        for (std::size_t i = 0; i < store_.size(); ++i)
            for (int d = 0; d < D; ++d) p[static_cast<std::size_t>(d)] += static_cast<double>(m[i]) * static_cast<double>(v[i][d]);
        std::array<units::momentum, D> out;
        for (std::size_t d = 0; d < D; ++d) out[d] = units::momentum::from_value(p[d]);
        return out;
    }

    units::mass total_mass() const {
        double s = 0;
        for (Real m : store_.template get<field::mass>()) s += static_cast<double>(m);
        return units::mass::from_value(s);
    }

private:
    static units::length_vector<D> as_lengths(const vector& p) {
        units::length_vector<D> out;
        for (std::size_t d = 0; d < D; ++d) out[d] = units::length::from_value(static_cast<double>(p[static_cast<int>(d)]));
        return out;
    }

    void check_time_step() {
        if (store_.empty()) return;
        const double limit = settings_.max_rayleigh_fraction * min_rayleigh_time_;
        // The step as asked for, not as rounded to Real: a float step of exactly the limit rounds up
        // by up to half an ulp, and that must not refuse it.
        if (settings_.time_step.value() > limit) {
            throw invalid_parameter("time_step",
                                    "time_step = " + detail::to_text(static_cast<double>(dt_)) +
                                        " s is out of range: expected <= " + detail::to_text(limit) + " s, which is " +
                                        detail::to_text(settings_.max_rayleigh_fraction) +
                                        " x the Rayleigh time " + detail::to_text(min_rayleigh_time_) +
                                        " s of the smallest particle (raise max_rayleigh_fraction to allow more)");
        }
        checked_ = true;
    }

    void update_neighbors() {
        if (must_rebuild_) {
            rebuild_neighbors({});
            return;
        }
        const auto& x = store_.template get<field::position>();
        if (!neighbor_.needs_rebuild(x)) return;
        rebuild_neighbors({});
        // Only here are the replaced list (now in scratch_pairs_) and the new one lists of the same
        // particles in the same numbering, so a search may compare them to find contacts it missed
        // (verlet_list with check_every > 1); a simulation_error it throws fails the step.
        if constexpr (requires(neighbor_engine& e, const pair_list& p, const std::vector<Real>& r) {
                          e.audit_rebuild(p, p, r);
                      }) {
            neighbor_.audit_rebuild(scratch_pairs_, pairs_, store_.template get<field::radius>());
        }
    }

    std::string who(std::size_t i) const {
        return "particle " + std::to_string(i) + " (id " + std::to_string(store_.template get<field::id>()[i]) + ")";
    }

    static constexpr const char* real_name() { return std::is_same_v<Real, float> ? "float" : "double"; }

    /// Refuses spheres that overlap each other or a wall by more than the tolerance, or lie beyond
    /// a wall. Only the spheres added since the last check are looked at: a running pile has
    /// overlaps of its own, and they are not placement errors.
    void check_placement() {
        const double tolerance = settings_.initial_overlap_tolerance;
        const std::size_t n = store_.size(), first = unchecked_from_;
        if (!(tolerance < std::numeric_limits<double>::infinity())) {
            unchecked_from_ = n;
            return;
        }
        if (must_rebuild_) rebuild_neighbors({});
        const auto& x = store_.template get<field::position>();
        const auto& r = store_.template get<field::radius>();
        std::vector<std::string> found;
        std::size_t count = 0;
        auto report = [&](std::string what) {
            ++count;
            if (found.size() < 5) found.push_back(std::move(what));
        };
        auto percent = [](double part, double whole) { return detail::to_text(100.0 * part / whole) + " %"; };
        for (std::size_t i = 0; i < n; ++i) {
            for (std::uint32_t k = pairs_.offsets[i]; k < pairs_.offsets[i + 1]; ++k) {
                const std::uint32_t j = pairs_.neighbors[k];
                if (j < first) continue; // j > i: both spheres were checked before
                const double overlap = static_cast<double>(r[i]) + static_cast<double>(r[j]) -
                                       static_cast<double>((x[i] - x[j]).norm());
                const double smaller = static_cast<double>(std::min(r[i], r[j]));
                if (overlap > tolerance * smaller)
                    report(who(i) + " and " + who(j) + " overlap by " + detail::to_text(overlap) + " m = " +
                           percent(overlap, smaller) + " of the smaller radius");
            }
        }
        walls_.for_each([&](const auto& wall, std::uint32_t id) {
            for (std::size_t i = first; i < n; ++i) {
                const double overlap = static_cast<double>(wall.contact(x[i], r[i]).overlap);
                const double radius = static_cast<double>(r[i]);
                if (!(overlap > tolerance * radius)) continue;
                if (overlap > radius)
                    report(who(i) + " lies outside wall " + std::to_string(id) + ": its centre is " +
                           detail::to_text(overlap - radius) + " m beyond the wall's surface (overlap " +
                           percent(overlap, radius) + " of its radius)");
                else
                    report(who(i) + " overlaps wall " + std::to_string(id) + " by " + detail::to_text(overlap) +
                           " m = " + percent(overlap, radius) + " of its radius");
            }
        });
        if (count == 0) {
            unchecked_from_ = n;
            return;
        }
        std::string list;
        for (const auto& f : found) list += (list.empty() ? "" : "; ") + f;
        if (count > found.size()) list += "; and " + std::to_string(count - found.size()) + " more";
        throw invalid_parameter("sphere.position",
                                "sphere.position: " + std::to_string(count) + " initial overlap" + (count > 1 ? "s" : "") +
                                    " out of range before the step: " + list + "; expected overlaps <= " +
                                    detail::to_text(100.0 * tolerance) +
                                    " % of the radius (initial_overlap_tolerance = " + detail::to_text(tolerance) +
                                    "): move the spheres apart or raise initial_overlap_tolerance");
    }

    /// A float coordinate far from the origin cannot place a small sphere: the spacing of the
    /// representable values there, ~|x| epsilon, must stay below a fraction of the smallest radius.
    void check_resolution() const {
        const double fraction = settings_.position_resolution_fraction;
        if (store_.empty() || !(fraction < std::numeric_limits<double>::infinity())) return;
        const auto& x = store_.template get<field::position>();
        Real far = 0;
        for (std::size_t i = 0; i < x.size(); ++i)
            for (int d = 0; d < D; ++d) far = std::max(far, std::abs(x[i][d]));
        if (!std::isfinite(far)) return; // the watchdog names a non-finite position
        const double resolution = static_cast<double>(far) * static_cast<double>(std::numeric_limits<Real>::epsilon());
        const double allowed = fraction * static_cast<double>(min_radius_);
        if (resolution <= allowed) return;
        std::size_t i = 0;
        while (i + 1 < x.size() && x[i].cwiseAbs().maxCoeff() != far) ++i;
        throw simulation_error("position resolution: " + who(i) + " lies " + detail::to_text(static_cast<double>(far)) +
                               " m from the origin along an axis, where " + real_name() + " resolves only " +
                               detail::to_text(resolution) + " m, which is " +
                               detail::to_text(100.0 * resolution / static_cast<double>(min_radius_)) +
                               " % of the smallest radius " + detail::to_text(static_cast<double>(min_radius_)) +
                               " m; expected <= " + detail::to_text(100.0 * fraction) +
                               " % (position_resolution_fraction): move the origin next to the particles or use double");
    }

    /// The watchdog's pass: true/false per particle folded without branches, so it costs about as
    /// much as one integrator loop; only a failure pays for finding and describing the culprit.
    std::optional<std::string> watch() const {
        const auto& x = store_.template get<field::position>();
        const auto& v = store_.template get<field::velocity>();
        const auto& r = store_.template get<field::radius>();
        const std::size_t n = store_.size();
        constexpr Real big = std::numeric_limits<Real>::max();
        bool ok = true;
        for (std::size_t i = 0; i < n; ++i) {
            bool good = true;
            for (int d = 0; d < D; ++d) {
                good &= x[i][d] >= lower_[d];
                good &= x[i][d] <= upper_[d];
            }
            const Real v2 = v[i].squaredNorm();
            good &= v2 <= big;
            good &= v2 <= speed_per_radius2_ * r[i] * r[i];
            ok &= good;
        }
        if constexpr (rotating) {
            const auto& w = store_.template get<field::angular_velocity>();
            for (std::size_t i = 0; i < n; ++i) ok &= squared_norm(w[i]) <= big;
        }
        if (ok) return std::nullopt;
        return "watchdog: " + describe_failure();
    }

    /// The first bad value, looking at every position first, then every velocity, then every
    /// angular velocity: a NaN spreads through the forces within the step, and the particle whose
    /// position went bad is where it came from.
    std::string describe_failure() const {
        const auto& x = store_.template get<field::position>();
        const auto& v = store_.template get<field::velocity>();
        const auto& r = store_.template get<field::radius>();
        const std::size_t n = store_.size();
        auto value = [](auto q) { return std::isnan(q) ? std::string("nan") : detail::to_text(static_cast<double>(q)); };
        auto component = [](const char* name, int d) { return std::string(name) + "[" + std::to_string(d) + "]"; };
        for (std::size_t i = 0; i < n; ++i)
            for (int d = 0; d < D; ++d) {
                if (!std::isfinite(x[i][d])) return who(i) + ": " + component("position", d) + " = " + value(x[i][d]) + " m";
                if (!(x[i][d] >= lower_[d] && x[i][d] <= upper_[d]))
                    return who(i) + ": " + component("position", d) + " = " + value(x[i][d]) +
                           " m is outside the domain [" + value(lower_[d]) + ", " + value(upper_[d]) + "] m";
            }
        for (std::size_t i = 0; i < n; ++i)
            for (int d = 0; d < D; ++d)
                if (!std::isfinite(v[i][d])) return who(i) + ": " + component("velocity", d) + " = " + value(v[i][d]) + " m/s";
        if constexpr (rotating) {
            const auto& w = store_.template get<field::angular_velocity>();
            for (std::size_t i = 0; i < n; ++i) {
                if constexpr (D == 2) {
                    if (!std::isfinite(w[i])) return who(i) + ": angular_velocity = " + value(w[i]) + " rad/s";
                } else {
                    for (int d = 0; d < 3; ++d)
                        if (!std::isfinite(w[i][d]))
                            return who(i) + ": " + component("angular_velocity", d) + " = " + value(w[i][d]) + " rad/s";
                }
            }
        }
        const double dt = static_cast<double>(dt_);
        for (std::size_t i = 0; i < n; ++i) {
            double speed2 = 0;
            for (int d = 0; d < D; ++d) speed2 += static_cast<double>(v[i][d]) * static_cast<double>(v[i][d]);
            const double travel = std::sqrt(speed2) * dt, radius = static_cast<double>(r[i]);
            if (!(travel <= settings_.max_step_fraction * radius) || !(speed2 <= static_cast<double>(std::numeric_limits<Real>::max())))
                return who(i) + ": speed " + detail::to_text(std::sqrt(speed2)) + " m/s carries it |v| dt = " +
                       detail::to_text(travel) + " m = " + detail::to_text(travel / radius) +
                       " radii per step; expected <= max_step_fraction = " +
                       detail::to_text(settings_.max_step_fraction) +
                       " radii (it could pass through a contact: lower the time step)";
        }
        return "a state value is out of range";
    }

    [[noreturn]] void fail(std::uint64_t failing_step, const std::string& problem) {
        std::string message = "step " + std::to_string(failing_step) + " (t = " +
                              detail::to_text(static_cast<double>(failing_step) * static_cast<double>(dt_)) +
                              " s): " + problem;
        if (!settings_.on_failure) throw simulation_error(message);
        assign_state(last_good_);
        message += " [the state before this step, after step " + std::to_string(step_) +
                   ", was restored and handed to on_failure]";
        const simulation_error error(message);
        settings_.on_failure(*this, error);
        throw error;
    }

    template <class T>
    static bool all_finite(const T& v) {
        if constexpr (std::is_floating_point_v<T>) {
            return std::isfinite(v);
        } else if constexpr (std::is_integral_v<T>) {
            return true;
        } else {
            return v.allFinite();
        }
    }

    void validate_state(const state& s) const {
        auto bad = [](const std::string& what) { throw invalid_parameter("state", "state does not fit the simulation: " + what); };
        const std::size_t n = s.particles.size();
        [&]<class... Fs>(type_list<Fs...>) {
            auto check = [&]<class F>() {
                const auto& a = s.particles.template get<F>();
                if (a.size() != n)
                    bad(std::string("field '") + F::name + "' holds " + std::to_string(a.size()) + " values for " +
                        std::to_string(n) + " particles");
                for (std::size_t i = 0; i < n; ++i)
                    if (!all_finite(a[i])) bad(std::string("field '") + F::name + "' of particle " + std::to_string(i) + " is not finite");
            };
            (check.template operator()<Fs>(), ...);
        }(fields{});
        auto positive = [&]<class F>() {
            const auto& a = s.particles.template get<F>();
            for (std::size_t i = 0; i < n; ++i)
                if (!(a[i] > 0)) bad(std::string(F::name) + " of particle " + std::to_string(i) + " = " + detail::to_text(a[i]) + ", expected > 0");
        };
        positive.template operator()<field::radius>();
        positive.template operator()<field::mass>();
        if constexpr (store_type::template has<field::inertia>) positive.template operator()<field::inertia>();
        std::vector<std::uint64_t> ids = s.particles.template get<field::id>();
        std::sort(ids.begin(), ids.end());
        if (!ids.empty() && ids.back() >= s.next_id)
            bad("id " + std::to_string(ids.back()) + " is not below next_id " + std::to_string(s.next_id));
        if (std::adjacent_find(ids.begin(), ids.end()) != ids.end()) bad("two particles share an id");
        const pair_list& p = s.pairs;
        if (p.offsets.size() != n + 1) bad("the pair list has " + std::to_string(p.offsets.size()) + " offsets for " + std::to_string(n) + " particles (expected n + 1)");
        if (p.offsets.front() != 0 || p.offsets.back() != p.neighbors.size())
            bad("the pair list's offsets do not span its " + std::to_string(p.neighbors.size()) + " entries");
        for (std::size_t i = 0; i < n; ++i)
            if (p.offsets[i + 1] < p.offsets[i]) bad("the pair list's offsets decrease at particle " + std::to_string(i));
        for (std::size_t i = 0; i < n; ++i) {
            for (std::uint32_t k = p.offsets[i]; k < p.offsets[i + 1]; ++k) {
                const std::uint32_t j = p.neighbors[k];
                if (j <= i || j >= n || (k > p.offsets[i] && j <= p.neighbors[k - 1]))
                    bad("row " + std::to_string(i) + " of the pair list is not a sorted list of particles after it below " + std::to_string(n));
            }
        }
        if constexpr (has_history) {
            if (s.pair_history.size() != p.neighbors.size())
                bad("the contact history has " + std::to_string(s.pair_history.size()) + " entries for " + std::to_string(p.neighbors.size()) + " pairs");
            for (const auto& h : s.pair_history)
                if (!all_finite(h)) bad("a contact history entry is not finite");
            if (s.wall_history.size() != walls_.size())
                bad("the wall history has " + std::to_string(s.wall_history.size()) + " walls; the simulation has " + std::to_string(walls_.size()));
            for (const auto& row : s.wall_history) {
                if (row.size() != n) bad("a wall history row has " + std::to_string(row.size()) + " entries for " + std::to_string(n) + " particles");
                for (const auto& h : row)
                    if (!all_finite(h)) bad("a wall history entry is not finite");
            }
        } else {
            if (!s.pair_history.empty() || !s.wall_history.empty()) bad("it carries contact history, and this contact law keeps none");
        }
        if (!(std::isfinite(s.time) && s.time >= 0)) bad("time = " + detail::to_text(s.time) + " s, expected finite and >= 0");
        if (!(s.min_rayleigh_time > 0)) bad("min_rayleigh_time = " + detail::to_text(s.min_rayleigh_time) + " s, expected > 0");
    }

    void assign_state(state s) {
        store_ = std::move(s.particles);
        pairs_ = std::move(s.pairs);
        if constexpr (has_history) {
            history_.values() = std::move(s.pair_history);
            wall_history_ = std::move(s.wall_history);
        }
        step_ = s.step;
        time_ = s.time;
        next_id_ = s.next_id;
        min_rayleigh_time_ = s.min_rayleigh_time;
        update_min_radius();
        unchecked_from_ = store_.size();
        // The stored forces are those the next step starts from; the list is rebuilt (see restore_state).
        must_rebuild_ = true;
        forces_current_ = true;
        checked_ = false;
    }

    void update_min_radius() {
        min_radius_ = std::numeric_limits<Real>::infinity();
        for (Real r : store_.template get<field::radius>()) min_radius_ = std::min(min_radius_, r);
    }

    void rebuild_neighbors(const std::vector<std::uint32_t>& index_map) {
        check_resolution();
        neighbor_.build(store_.template get<field::position>(), store_.template get<field::radius>(), scratch_pairs_);
        history_.remap(pairs_, scratch_pairs_, index_map);
        std::swap(pairs_, scratch_pairs_);
        must_rebuild_ = false;
        ++neighbor_builds_;
    }

    /// The forces of the current state, after a change made outside step(). Only a time step may
    /// advance the contact history: re-evaluating must neither stretch the tangential springs by
    /// another v_t dt nor otherwise touch them.
    void refresh_forces() {
        if constexpr (has_history) {
            const std::vector<history_type> pair_saved = history_.values();
            const typename kernel::wall_history_table wall_saved = wall_history_;
            compute_forces(Real(0));
            history_.values() = pair_saved;
            wall_history_ = wall_saved;
        } else {
            compute_forces(Real(0));
        }
    }

    void compute_forces(Real dt) {
        auto& f = store_.template get<field::force>();
        std::fill(f.begin(), f.end(), vector::Zero());
        if constexpr (rotating) {
            auto& t = store_.template get<field::torque>();
            std::fill(t.begin(), t.end(), zero_value<spin>());
        }
        [&]<std::size_t... I>(std::index_sequence<I...>) {
            (std::get<I>(body_forces_).apply(store_, std::get<I>(body_constants_)), ...);
        }(std::index_sequence_for<BodyForces...>{});
        kernel::pair_forces(store_, pairs_, history_, pp_params_, dt);
        kernel::wall_forces(store_, walls_, wall_params_, wall_history_, dt);
        forces_current_ = true;
    }

    settings settings_;
    Real dt_ = 0;
    typename Law::template params<Real> pp_params_{};
    store_type store_;
    neighbor_engine neighbor_;
    pair_list pairs_, scratch_pairs_;
    /// Lists built, for neighbor_statistics() of searches that do not count their own.
    std::uint64_t neighbor_builds_ = 0;
    [[no_unique_address]] pair_history<history_type> history_;
    walls_type walls_;
    std::vector<typename Law::template params<Real>> wall_params_;
    [[no_unique_address]] typename kernel::wall_history_table wall_history_;
    [[no_unique_address]] std::tuple<BodyForces...> body_forces_;
    /// Each body force's per-run constant (gravity: its acceleration vector), computed once.
    [[no_unique_address]] std::tuple<std::remove_cvref_t<decltype(std::declval<const BodyForces&>().template prepare<Real, D>())>...>
        body_constants_;
    std::uint64_t next_id_ = 0;
    std::uint64_t step_ = 0;
    double time_ = 0;
    double min_rayleigh_time_ = std::numeric_limits<double>::infinity();
    Real min_radius_ = std::numeric_limits<Real>::infinity();
    /// The watchdog's bounds: the domain (or the largest finite values) and (max_step_fraction/dt)^2.
    vector lower_ = vector::Zero(), upper_ = vector::Zero();
    Real speed_per_radius2_ = 0;
    /// Spheres from this index on have not had their placement checked.
    std::size_t unchecked_from_ = 0;
    /// The state before the current step, kept only when settings::on_failure is set.
    state last_good_;
    bool must_rebuild_ = true;
    bool forces_current_ = false;
    bool checked_ = false;
};

} // namespace talus
