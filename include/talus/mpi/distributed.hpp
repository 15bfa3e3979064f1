#pragma once
// mpi::distributed<Sim>: one simulation's particles spread over the ranks of a communicator, in
// slabs along one axis (slabs.hpp). Each rank owns the particles in its slab and holds full-shell
// ghosts: copies of the other ranks' particles within the ghost width of its slab. Every pair
// that touches an owned particle is then evaluated on that rank, so no force is sent back; a pair
// across a plane is evaluated on both sides (docs/scaling.md says why).
//
// The result is the serial run's, bit for bit. A particle's force is its body force, then the
// pair contributions in the order of the particles, then its walls (contact_kernel). Each rank
// keeps its particles (owned and ghosts) in the serial run's order: the order of (the Z-order
// code at the last spatial sort, id), which a rank computes for its own particles alone
// (pipeline::sort_particles), and in which the particles of a run that was handed over, or that
// has not sorted yet, keep their serial index. Each pair is evaluated from the same particle as
// in the serial run, with the same inputs: ghosts are refreshed before every force evaluation.
// The contact history of a pair is exact on every rank that owns one of its particles, and
// travels with a particle that migrates, keyed by the two particles' ids.
//
// Walls, body forces and the time step are the scene's, on every rank; so are the placement
// check and the time-step guard. Not yet distributed: periodic spaces and cohesive (ranged) laws
// (docs/scaling.md).
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "talus/check/placement_check.hpp"
#include "talus/core/error.hpp"
#include "talus/core/fields.hpp"
#include "talus/core/index_map.hpp"
#include "talus/core/type_list.hpp"
#include "talus/core/units.hpp"
#include "talus/core/vec.hpp"
#include "talus/mpi/communicator.hpp"
#include "talus/mpi/history_table.hpp"
#include "talus/mpi/slabs.hpp"
#include "talus/pipeline/simulation.hpp"

namespace talus::mpi {

/// Where the slabs lie: the axis they cut, and the extent along it that the balancer divides
/// (particles outside it belong to the end slabs).
struct decomposition {
    int axis = 0;
    units::length lower = units::length::from_value(0.0);
    units::length upper = units::length::from_value(0.0);
    /// Re-place the planes by particle count at every this many rebuilds (0: equal slabs for ever).
    std::uint64_t balance_every = 1;
};

template <class Sim>
class distributed {
public:
    using state = typename Sim::state;
    using store_type = typename Sim::store_type;
    using history_type = typename Sim::history_type;
    using Real = typename Sim::real_type;
    static constexpr int D = Sim::dimension;
    using vector = vec<Real, D>;
    static_assert(!Sim::periodic, "mpi::distributed: periodic spaces are not distributed yet");
    static_assert(!Sim::kernel::ranged, "mpi::distributed: cohesive (ranged) laws are not distributed yet");

    /// Takes over `sim`, which every rank builds the same (settings, walls, particles): each rank
    /// keeps its own slab's particles and the ghosts it needs. Refuses, on every rank, settings
    /// that differ between ranks and a rank count that the extent cannot be split into.
    distributed(Sim sim, communicator comm, decomposition where)
        : sim_(std::move(sim)), comm_(comm), where_(where) {
        require(where.axis >= 0 && where.axis < D, "decomposition.axis", where.axis, "", "0 to " + std::to_string(D - 1));
        agree_on_settings();
        std::optional<std::string> problem;
        try {
            sim_.prepare();
        } catch (const std::exception& e) {
            problem = e.what();
        }
        comm_.template agree<simulation_error>(problem);
        state& s = sim_.run_state();
        const std::size_t n = s.particles.size();
        total_ = n;
        keys_.resize(n);
        for (std::size_t i = 0; i < n; ++i) keys_[i] = {0, i};
        width_ = ghost_width();
        const auto x = std::as_const(s.particles).template get<field::position>();
        try {
            slabs_ = slabs(comm_.size(), where.lower.value(), where.upper.value(), width_);
        } catch (const invalid_parameter& e) {
            problem = e.what();
        }
        comm_.template agree<simulation_error>(problem);
        if (where.balance_every > 0) {
            std::vector<double> all;
            for (std::size_t i = 0; i < n; ++i) all.push_back(static_cast<double>(x[i][where.axis]));
            // Every rank holds every particle here: each counts a share, so the sum is N.
            std::vector<double> share;
            for (std::size_t i = static_cast<std::size_t>(comm_.rank()); i < n; i += static_cast<std::size_t>(comm_.size()))
                share.push_back(all[i]);
            slabs_.balance(share, comm_);
        }
        // The handed-over state is whole on every rank: its history is exact everywhere.
        histories known = collect(s, true);
        owner_.assign(n, comm_.rank());
        std::vector<char> keep(n);
        for (std::size_t i = 0; i < n; ++i) keep[i] = slabs_.owner(static_cast<double>(x[i][where.axis])) == comm_.rank();
        compact(s, keep);
        build_ghosts_and_lists(std::move(known), false);
    }

    // ---- running -----------------------------------------------------------------------------

    void step() {
        auto& st = sim_.stages();
        state& s = sim_.run_state();
        const std::uint64_t this_step = s.step + 1;
        // As the serial step begins: the time-step guard (every rank adds every sphere, so every
        // rank holds the same smallest Rayleigh time and throws alike), then the placement check
        // of the spheres added since the last step.
        sim_.check_time_step();
        if (unchecked_) check_placement();
        // A problem that one rank meets before the rebuild vote does not end its step at once:
        // the others wait for its ghosts and its vote, so it still sends both, and the vote tells
        // every rank, which all end the step there. After the vote each rank's work is its own
        // until the agreement at the end.
        std::optional<std::string> problem;
        auto attempt = [&](auto&& work) {
            if (problem) return;
            try {
                work();
            } catch (const std::exception& e) {
                problem = e.what();
            }
        };
        attempt([&] {
            if (added_) refresh_after_insertion();
            st.integrate_before_forces(s);
            st.move_walls(s);
            st.move_particles(s);
        });
        bool stopped = false;
        try {
            forward();
            st.update_neighbors(
                s, false,
                [&](bool due) {
                    const auto [rebuild, failed] = comm_.any_of_each(due, problem.has_value());
                    if (failed) throw stopped_by_vote{};
                    return rebuild;
                },
                [&](bool sort_due, bool) { exchange(sort_due); });
        } catch (const stopped_by_vote&) {
            stopped = true;
        } catch (const std::exception& e) {
            problem = e.what();
        }
        if (!stopped) attempt([&] {
            st.compute_forces(s);
            clear_ghost_forces();
            st.integrate_after_forces(s);
            st.advance_clock(s);
        });
        if (!problem && !stopped && sim_.config().watchdog) problem = sim_.watchdog().check(s.particles, st.exec());
        if (!problem && !stopped && st.deep_contact_found())
            problem = sim_.deep_overlap_check().describe(s.particles, s.pairs, s.wall_contacts, st.walls(), st.space());
        if (problem) *problem = "step " + std::to_string(this_step) + ": " + *problem;
        comm_.agree(problem);
    }
    void run_steps(std::uint64_t n) {
        for (std::uint64_t k = 0; k < n; ++k) step();
    }

    // ---- particles in and out (every rank calls these alike) ---------------------------------

    /// Removes the owned particles for which pred(local_particles(), i) holds, at once (between
    /// steps, as simulation::remove_if); returns how many were removed over all ranks. The others
    /// keep their forces, and the ghosts and lists are made again.
    template <class Pred>
    std::uint64_t remove_if(Pred&& pred) {
        state& s = sim_.run_state();
        histories known = collect(s, false);
        std::uint64_t removed = 0;
        // A predicate that throws on one rank must not leave the others waiting in the sum.
        std::optional<std::string> problem;
        try {
            for (std::size_t i = 0; i < s.particles.size(); ++i)
                if (owns(i) && pred(std::as_const(s.particles), i)) {
                    owner_[i] = removed_owner;
                    ++removed;
                }
        } catch (const std::exception& e) {
            problem = std::string("remove_if: ") + e.what();
        }
        try {
            comm_.agree(problem);
        } catch (const simulation_error&) {
            // Every rank throws: none removes anything.
            for (std::size_t i = 0; i < s.particles.size(); ++i)
                if (owner_[i] == removed_owner) owner_[i] = comm_.rank();
            throw;
        }
        const std::uint64_t total = comm_.sum(removed);
        if (total > 0) migrate_and_rebuild(std::move(known), false);
        total_ -= total;
        return total;
    }

    /// Adds a sphere (simulation::add_sphere) with the next id: every rank calls it with the same
    /// sphere, and the rank whose slab holds it keeps it. The next step first evaluates the
    /// forces of the new state, as a serial run's next step does after add_sphere. The placement
    /// check of the serial facade is not made here.
    void add_sphere(const typename Sim::sphere& p) {
        // The ghost shell was made for the largest radius at the hand-over.
        require(p.radius.value() <= largest_radius_, "sphere.radius", p.radius.value(), "m",
                "<= " + detail::to_text(largest_radius_) +
                    " m, the largest radius when the run was distributed (the ghost shell's width rests on it)");
        const std::size_t i = sim_.add_sphere(p);
        const auto x = std::as_const(sim_.run_state().particles).template get<field::position>();
        const std::uint64_t id = sim_.run_state().particles.template get<field::id>()[i];
        keys_.push_back({std::numeric_limits<std::uint64_t>::max(), id});
        owner_.push_back(slabs_.owner(static_cast<double>(x[i][where_.axis])));
        if (!unchecked_) unchecked_ = id;
        ++total_;
        added_ = true;
    }

    /// The placement check of the spheres added since the last check (simulation::check_placement),
    /// over all ranks: each new sphere is checked on the ranks that hold it against the particles
    /// near it and the walls, and a problem found on any rank is thrown on every rank. The forces
    /// of the new state are evaluated here, as the next step would first do.
    void check_placement() {
        if (!unchecked_) return; // the same on every rank: every rank adds every sphere
        std::optional<std::string> problem;
        try {
            if (added_) refresh_after_insertion();
            // The new spheres come last in the serial order (their keys are the largest), so they
            // are the end of every rank's store.
            state& s = sim_.run_state();
            std::size_t first = s.particles.size();
            while (first > 0 && keys_[first - 1].code == std::numeric_limits<std::uint64_t>::max() &&
                   keys_[first - 1].tie >= *unchecked_)
                --first;
            check::placement_check placement(sim_.config().initial_overlap_tolerance);
            placement.mark_checked(first);
            placement.check(s.particles, s.pairs, sim_.walls(), sim_.space());
        } catch (const std::exception& e) {
            problem = e.what();
        }
        unchecked_.reset();
        comm_.agree_on_input("sphere.position", problem);
    }

    // What insertion (insert/random_sequential.hpp) places into: it keeps a new sphere clear of
    // this rank's particles, owned and ghosts, and places it only where no rank objects
    // (any_rank), so every rank draws and accepts the same spheres.
    static constexpr int dimension = D;
    using sphere = typename Sim::sphere;
    const store_type& particles() const { return sim_.run_state().particles; }
    std::uint32_t species_count() const { return sim_.species_count(); }
    const auto& space() const { return sim_.space(); }
    bool any_rank(bool mine) const { return comm_.any(mine); }

    // ---- what it holds -----------------------------------------------------------------------

    const communicator& comm() const { return comm_; }
    /// The scene (settings, walls, stages) with this rank's share of the state.
    const Sim& scene() const { return sim_; }
    /// The walls, for a change that every rank makes alike between steps (an outlet that opens).
    typename Sim::walls_type& walls() { return sim_.walls(); }
    const slabs& subdomains() const { return slabs_; }
    std::size_t owned_count() const { return owned_; }
    std::size_t ghost_count() const { return sim_.run_state().particles.size() - owned_; }
    /// Particles over all ranks (known on every rank without a message: every rank adds the same
    /// spheres and learns how many were removed).
    std::uint64_t particle_count() const { return total_; }
    std::uint64_t step_count() const { return sim_.run_state().step; }
    const traffic& sent() const { return traffic_; }
    /// This rank's particles (owned and ghosts, in the serial order) and whether each is owned.
    const store_type& local_particles() const { return sim_.run_state().particles; }
    bool owns(std::size_t i) const { return owner_[i] == comm_.rank(); }

    /// The particles alone (no lists, no history) on rank 0, in the serial run's order: what a
    /// snapshot or a whole-scene observable needs. The other ranks get nothing. Every rank must call it.
    std::optional<store_type> gather_particles() const {
        auto whole = gather_parts(false);
        if (!whole) return std::nullopt;
        return std::move(whole->all.particles);
    }

    /// The whole state on rank 0, in the serial run's order, with its lists and history: what the
    /// serial run holds at this step (a checkpoint writes it; a restart on any rank count reads
    /// it). The other ranks get nothing. Every rank must call it.
    std::optional<state> gather() const {
        auto whole = gather_parts(true);
        if (!whole) return std::nullopt;
        // The lists of the whole state, from a copy of the stages (the run's own search keeps
        // its reference positions).
        auto stages = sim_.stages();
        stages.rebuild_neighbors(whole->all);
        std::vector<int> everywhere(whole->all.particles.size(), 0);
        fill_history(whole->all, whole->known, everywhere, 0);
        return std::move(whole->all);
    }

    /// A particle's place in the serial order: (Z-order code at the last sort, id), or (0,
    /// serial index) before the first sort of a run that was handed over. Particles sorted by
    /// it over all ranks are in the serial run's order.
    struct order_key {
        std::uint64_t code = 0, tie = 0;
        bool operator<(const order_key& o) const { return code != o.code ? code < o.code : tie < o.tie; }
    };
    const order_key& order_of(std::size_t i) const { return keys_[i]; }

private:
    /// Thrown on every rank alike when the rebuild vote says that some rank met a problem.
    struct stopped_by_vote {};

    struct pair_entry {
        std::uint64_t a, b;
        history_type h;
    };
    struct wall_entry {
        std::uint64_t id;
        std::uint32_t wall;
        history_type h;
    };
    /// Contact history by the ids of the particles (a pair: under (lower id, higher id), seen
    /// from the particle of the lower id) and of the walls (under (id, wall)).
    struct histories {
        history_table<history_type> pairs;
        history_table<history_type> walls;
    };

    struct gathered {
        state all;
        histories known;
    };
    /// Every rank's owned particles (and, with `history`, their contact history) on rank 0, in the
    /// serial order; the state's clock and counters are this rank's (every rank's are the same).
    std::optional<gathered> gather_parts(bool history) const {
        const state& s = sim_.run_state();
        std::vector<char> out;
        put(out, static_cast<std::uint64_t>(owned_));
        for (std::size_t i = 0; i < s.particles.size(); ++i)
            if (owns(i)) pack_particle(out, s.particles, i);
        const histories mine = history ? collect(s, false) : histories{};
        put(out, static_cast<std::uint64_t>(mine.pairs.size()));
        for (const auto& e : mine.pairs.entries()) put(out, pair_entry{e.a, e.b, e.value});
        put(out, static_cast<std::uint64_t>(mine.walls.size()));
        for (const auto& e : mine.walls.entries()) put(out, wall_entry{e.a, static_cast<std::uint32_t>(e.b), e.value});
        const auto all = comm_.gather_to_root(out);
        if (comm_.rank() != 0) return std::nullopt;
        gathered whole;
        whole.all.step = s.step;
        whole.all.time = s.time;
        whole.all.next_id = s.next_id;
        whole.all.min_rayleigh_time = s.min_rayleigh_time;
        std::vector<order_key> keys;
        for (const auto& bytes : all) {
            reader in{bytes};
            const auto n = in.template get<std::uint64_t>();
            for (std::uint64_t k = 0; k < n; ++k) keys.push_back(unpack_particle(in, whole.all.particles));
            read_histories(in, whole.known);
        }
        order(whole.all.particles, keys, nullptr);
        return whole;
    }

    /// Appends to `known` the counted pair entries, then the counted wall entries, that a rank sent.
    static void read_histories(reader& in, histories& known) {
        const auto pairs = in.template get<std::uint64_t>();
        known.pairs.reserve(known.pairs.size() + pairs);
        for (std::uint64_t k = 0; k < pairs; ++k) {
            const auto e = in.template get<pair_entry>();
            known.pairs.insert(e.a, e.b, e.h);
        }
        const auto walls = in.template get<std::uint64_t>();
        known.walls.reserve(known.walls.size() + walls);
        for (std::uint64_t k = 0; k < walls; ++k) {
            const auto e = in.template get<wall_entry>();
            known.walls.insert(e.id, e.wall, e.h);
        }
    }

    void agree_on_settings() {
        // A message's pieces must be the same on both sides, so the communicators' piece sizes
        // are compared first, by reductions: the comparisons below send in pieces themselves.
        for (const auto& [value, name] : {std::pair{comm_.message_limit(), "message_limit"}, std::pair{comm_.step_piece(), "step_piece"}}) {
            const double lowest = comm_.min(static_cast<double>(value)), highest = comm_.max(static_cast<double>(value));
            if (lowest != highest)
                throw simulation_error(std::string("mismatched settings across ranks: the communicator's ") + name + " is " +
                                       detail::to_text(lowest) + " bytes on some rank and " + detail::to_text(highest) +
                                       " on another; every rank must build the same communicator");
        }
        const auto& c = sim_.config();
        const state& s = sim_.run_state();
        auto same = [&](double value, const std::string& name) {
            std::uint64_t bits = 0;
            std::memcpy(&bits, &value, sizeof bits);
            const auto all = comm_.gather_all(bits);
            std::optional<std::string> problem;
            for (std::size_t r = 1; r < all.size(); ++r)
                if (all[r] != all[0]) {
                    double other = 0;
                    std::memcpy(&other, &all[r], sizeof other);
                    double first = 0;
                    std::memcpy(&first, &all[0], sizeof first);
                    problem = "mismatched settings across ranks: " + name + " is " + detail::to_text(first) + " on rank 0 and " +
                              detail::to_text(other) + " on rank " + std::to_string(r) + "; every rank must build the same scene";
                    break;
                }
            if (comm_.rank() == 0) comm_.template agree<simulation_error>(problem);
            else comm_.template agree<simulation_error>(std::nullopt);
        };
        same(c.time_step.value(), "time_step");
        same(static_cast<double>(s.particles.size()), "the particle count");
        same(static_cast<double>(sim_.walls().size()), "the wall count");
        same(static_cast<double>(s.step), "the step");
        same(static_cast<double>(c.sort_interval), "sort_interval");
        same(where_.lower.value(), "decomposition.lower");
        same(where_.upper.value(), "decomposition.upper");
        same(static_cast<double>(where_.axis), "decomposition.axis");
        double mass = 0;
        for (const Real m : s.particles.template get<field::mass>()) mass += static_cast<double>(m);
        same(mass, "the particles' total mass");
    }

    /// The ghost shell: every particle that can touch an owned one before the next rebuild lies
    /// within 2 r_max + the lists' reach of the slab (each moves less than half the skin).
    double ghost_width() {
        Real r_max = 0;
        for (const Real r : sim_.run_state().particles.template get<field::radius>()) r_max = std::max(r_max, r);
        largest_radius_ = comm_.max(static_cast<double>(r_max));
        return 2.0 * largest_radius_ + static_cast<double>(sim_.stages().list_reach(sim_.run_state().particles));
    }

    template <class F>
    static void each_field(F&& f) {
        [&]<class... Fs>(type_list<Fs...>) { (f.template operator()<Fs>(), ...); }(typename store_type::fields{});
    }
    void pack_particle(std::vector<char>& out, const store_type& p, std::size_t i) const {
        put(out, keys_[i]);
        each_field([&]<class F>() { put(out, p.template get<F>()[i]); });
    }
    static order_key unpack_particle(reader& in, store_type& p) {
        const auto key = in.template get<order_key>();
        const std::size_t i = p.push_back_zero();
        each_field([&]<class F>() { p.template get<F>()[i] = in.template get<typename store_type::template value_type<F>>(); });
        return key;
    }

    /// A pair's history as every table holds it: under (lower id, higher id), seen from the
    /// particle of the lower id (the law's `mirrored` turns it round).
    static pair_entry recorded(std::uint64_t id_i, std::uint64_t id_j, const history_type& seen_from_i) {
        if (id_i < id_j) return {id_i, id_j, seen_from_i};
        return {id_j, id_i, Sim::law_type::template mirrored<Real, D>(seen_from_i)};
    }
    /// Sets `out` to the history of the pair (i, j) seen from i, if `table` holds it.
    static void seen_from_first(const histories& table, std::uint64_t id_i, std::uint64_t id_j, history_type& out) {
        if (id_i < id_j) {
            if (const history_type* h = table.pairs.find(id_i, id_j)) out = *h;
        } else if (const history_type* h = table.pairs.find(id_j, id_i)) {
            out = Sim::law_type::template mirrored<Real, D>(*h);
        }
    }

    /// The exact history this rank holds: pairs with an owned particle and the walls of owned
    /// particles (`all`: every entry, for a state that is whole). Zero entries are left out.
    histories collect(const state& s, bool all) const {
        histories out;
        if constexpr (Sim::has_history) {
            const auto id = s.particles.template get<field::id>();
            out.pairs.reserve(s.pair_history.size());
            for (std::size_t i = 0; i < s.pairs.particle_count(); ++i)
                for (std::uint32_t k = s.pairs.offsets[i]; k < s.pairs.offsets[i + 1]; ++k) {
                    const std::uint32_t j = s.pairs.neighbors[k];
                    if (!(all || owns(i) || owns(j)) || s.pair_history[k] == zero_value<history_type>()) continue;
                    const pair_entry e = recorded(id[i], id[j], s.pair_history[k]);
                    out.pairs.insert(e.a, e.b, e.h);
                }
            out.walls.reserve(s.wall_history.size());
            for (std::size_t i = 0; i < s.wall_contacts.particle_count(); ++i)
                for (std::uint32_t k = s.wall_contacts.offsets[i]; k < s.wall_contacts.offsets[i + 1]; ++k)
                    if ((all || owns(i)) && !(s.wall_history[k] == zero_value<history_type>()))
                        out.walls.insert(id[i], s.wall_contacts.neighbors[k], s.wall_history[k]);
        }
        return out;
    }

    /// Keeps the particles with keep[i] (and their keys and owners); the lists are rebuilt after.
    void compact(state& s, const std::vector<char>& keep) {
        s.particles.compact(keep);
        std::size_t next = 0;
        for (std::size_t i = 0; i < keep.size(); ++i)
            if (keep[i]) {
                keys_[next] = keys_[i];
                owner_[next] = owner_[i];
                ++next;
            }
        keys_.resize(next);
        owner_.resize(next);
    }

    /// Puts the store (and owners, if given) in the order of the keys.
    static void order(store_type& p, std::vector<order_key>& keys, std::vector<int>* owners) {
        const std::size_t n = keys.size();
        // At an exchange the particles that stayed come first, still in order, and the few that
        // arrived (migrants, ghosts) after them: those are sorted and merged in. Keys are unique
        // (the ids break ties), so this is the order a full sort gives.
        std::size_t in_order = std::min<std::size_t>(n, 1);
        while (in_order < n && keys[in_order - 1] < keys[in_order]) ++in_order;
        if (in_order == n) return;
        auto before = [&](std::uint32_t a, std::uint32_t b) { return keys[a] < keys[b]; };
        std::vector<std::uint32_t> rest(n - in_order), by(n);
        for (std::size_t k = in_order; k < n; ++k) rest[k - in_order] = static_cast<std::uint32_t>(k);
        std::sort(rest.begin(), rest.end(), before);
        std::size_t stayed = 0, arrived = 0, next = 0;
        while (stayed < in_order && arrived < rest.size())
            by[next++] = before(rest[arrived], static_cast<std::uint32_t>(stayed)) ? rest[arrived++]
                                                                                  : static_cast<std::uint32_t>(stayed++);
        while (stayed < in_order) by[next++] = static_cast<std::uint32_t>(stayed++);
        while (arrived < rest.size()) by[next++] = rest[arrived++];
        p.permute(by, execution{});
        std::vector<order_key> sorted(keys.size());
        for (std::size_t k = 0; k < by.size(); ++k) sorted[k] = keys[by[k]];
        keys.swap(sorted);
        if (owners) {
            std::vector<int> o(owners->size());
            for (std::size_t k = 0; k < by.size(); ++k) o[k] = (*owners)[by[k]];
            owners->swap(o);
        }
    }

    /// Every rank's exchange at a rebuild: the ghosts are dropped, owned particles that left the
    /// slab (or whose slab moved) go to their new owner with their history, the spatial sort
    /// gives the owned particles their new keys when due, and the ghosts are sent afresh.
    ///
    /// Without a spatial sort, the particles that a rank holds before and after keep their keys,
    /// so the old lists map onto the new ones by an order-preserving renumbering: their history
    /// then moves as in a serial rebuild (remap_history), and only the migrants' travels keyed by
    /// ids. Hashing every contact of the rank at each rebuild took 3.5 % of a 2-rank discharge's
    /// samples (docs/scaling.md).
    void exchange(bool sort_due) {
        const bool in_lists = Sim::has_history && !sort_due && strictly_ordered(keys_);
        migrate_and_rebuild(in_lists ? histories{} : collect(sim_.run_state(), false), sort_due, in_lists);
    }
    static bool strictly_ordered(const std::vector<order_key>& keys) {
        for (std::size_t i = 1; i < keys.size(); ++i)
            if (!(keys[i - 1] < keys[i])) return false;
        return true;
    }

    /// What the serial run's next step does first after spheres were added: lists for the new
    /// state, and its forces without advancing any history (simulation::refresh_forces).
    void refresh_after_insertion() {
        state& s = sim_.run_state();
        exchange(false);
        const auto pair_history = s.pair_history;
        const auto wall_history = s.wall_history;
        sim_.stages().compute_forces(s, Real(0));
        s.pair_history = pair_history;
        s.wall_history = wall_history;
        clear_ghost_forces();
        added_ = false;
    }

    /// `known`: the history keyed by ids (collect). With `in_lists` it is empty: the history stays
    /// in the lists, and the leaving particles' is read from them (exchange says when).
    void migrate_and_rebuild(histories known, bool sort_due, bool in_lists = false) {
        state& s = sim_.run_state();
        const std::size_t n = s.particles.size();
        const auto x = std::as_const(s.particles).template get<field::position>();
        const auto id = std::as_const(s.particles).template get<field::id>();
        if (where_.balance_every > 0 && traffic_.exchanges % where_.balance_every == 0) {
            std::vector<double> mine;
            for (std::size_t i = 0; i < n; ++i)
                if (owns(i)) mine.push_back(static_cast<double>(x[i][where_.axis]));
            slabs_.balance(std::move(mine), comm_);
        }
        const auto ranks = static_cast<std::size_t>(comm_.size());
        std::vector<std::vector<char>> out(ranks);
        std::vector<int> leaving_to(n, -1); // the rank an owned particle leaves for
        std::vector<char> keep(n, 0);
        {
            std::vector<std::uint64_t> count(ranks, 0);
            std::vector<std::vector<char>> particles(ranks);
            bool any_leaving = false;
            for (std::size_t i = 0; i < n; ++i) {
                if (!owns(i)) continue; // ghosts go; removed particles go for good
                const int to = slabs_.owner(static_cast<double>(x[i][where_.axis]));
                if (to == comm_.rank()) {
                    keep[i] = 1;
                    continue;
                }
                leaving_to[i] = to;
                any_leaving = true;
                ++traffic_.migrated;
                pack_particle(particles[static_cast<std::size_t>(to)], s.particles, i);
                ++count[static_cast<std::size_t>(to)];
            }
            std::vector<std::vector<pair_entry>> pairs(ranks);
            std::vector<std::vector<wall_entry>> walls(ranks);
            if (any_leaving) {
                if (in_lists) {
                    leaving_history_from_lists(s, leaving_to, pairs, walls);
                } else {
                    history_table<int> leaving; // under (id, 0)
                    for (std::size_t i = 0; i < n; ++i)
                        if (leaving_to[i] >= 0) leaving.insert(id[i], 0, leaving_to[i]);
                    for (const auto& e : known.pairs.entries()) {
                        int sent_to = -1;
                        for (const std::uint64_t who : {e.a, e.b}) {
                            const int* to = leaving.find(who, 0);
                            if (!to || *to == sent_to) continue;
                            pairs[static_cast<std::size_t>(*to)].push_back({e.a, e.b, e.value});
                            sent_to = *to;
                        }
                    }
                    for (const auto& e : known.walls.entries())
                        if (const int* to = leaving.find(e.a, 0))
                            walls[static_cast<std::size_t>(*to)].push_back({e.a, static_cast<std::uint32_t>(e.b), e.value});
                }
            }
            for (std::size_t r = 0; r < ranks; ++r) {
                put(out[r], count[r]);
                out[r].insert(out[r].end(), particles[r].begin(), particles[r].end());
                put(out[r], static_cast<std::uint64_t>(pairs[r].size()));
                for (const auto& e : pairs[r]) put(out[r], e);
                put(out[r], static_cast<std::uint64_t>(walls[r].size()));
                for (const auto& e : walls[r]) put(out[r], e);
            }
        }
        std::optional<lists_before> before;
        if (in_lists) {
            before.emplace();
            before->keys = keys_;
            before->owned.resize(n);
            for (std::size_t i = 0; i < n; ++i) before->owned[i] = owns(i);
        }
        compact(s, keep);
        for (const auto& bytes : out) traffic_.exchange_bytes += bytes.size();
        const auto in = comm_.exchange(out);
        for (const auto& bytes : in) {
            reader r{bytes};
            const auto arrivals = r.template get<std::uint64_t>();
            for (std::uint64_t k = 0; k < arrivals; ++k) {
                keys_.push_back(unpack_particle(r, s.particles));
                owner_.push_back(comm_.rank());
            }
            read_histories(r, known);
        }
        if (sort_due) resort();
        ++traffic_.exchanges;
        build_ghosts_and_lists(std::move(known), true, before ? &*before : nullptr);
    }

    /// The history that leaves with the particles of `leaving_to` (>= 0: the rank it goes to), read
    /// from the lists in the order collect() visits them, so the same entries go out in the same order.
    void leaving_history_from_lists(const state& s, const std::vector<int>& leaving_to,
                                    std::vector<std::vector<pair_entry>>& pairs,
                                    std::vector<std::vector<wall_entry>>& walls) const {
        if constexpr (Sim::has_history) {
            const auto id = s.particles.template get<field::id>();
            for (std::size_t i = 0; i < s.pairs.particle_count(); ++i)
                for (std::uint32_t k = s.pairs.offsets[i]; k < s.pairs.offsets[i + 1]; ++k) {
                    const std::uint32_t j = s.pairs.neighbors[k];
                    if (leaving_to[i] < 0 && leaving_to[j] < 0) continue;
                    if (s.pair_history[k] == zero_value<history_type>()) continue;
                    const pair_entry e = recorded(id[i], id[j], s.pair_history[k]);
                    const bool from_i = id[i] < id[j];
                    int sent_to = -1;
                    for (const int to : {leaving_to[from_i ? i : j], leaving_to[from_i ? j : i]}) {
                        if (to < 0 || to == sent_to) continue;
                        pairs[static_cast<std::size_t>(to)].push_back(e);
                        sent_to = to;
                    }
                }
            for (std::size_t i = 0; i < s.wall_contacts.particle_count(); ++i) {
                if (leaving_to[i] < 0) continue;
                for (std::uint32_t k = s.wall_contacts.offsets[i]; k < s.wall_contacts.offsets[i + 1]; ++k)
                    if (!(s.wall_history[k] == zero_value<history_type>()))
                        walls[static_cast<std::size_t>(leaving_to[i])].push_back({id[i], s.wall_contacts.neighbors[k], s.wall_history[k]});
            }
        } else {
            (void)s;
            (void)leaving_to;
            (void)pairs;
            (void)walls;
        }
    }

    /// The keys of a spatial sort at this step (pipeline::sort_particles over all the ranks'
    /// particles): the lowest corner and largest radius are the whole run's.
    void resort() {
        const state& s = sim_.run_state();
        const auto x = s.particles.template get<field::position>();
        const auto r = s.particles.template get<field::radius>();
        const auto id = s.particles.template get<field::id>();
        const std::uint64_t total = comm_.sum(static_cast<std::uint64_t>(s.particles.size()));
        if (total < 2) return;
        vector lo;
        Real r_max = 0;
        for (int d = 0; d < D; ++d) {
            double mine = std::numeric_limits<double>::infinity();
            for (std::size_t i = 0; i < s.particles.size(); ++i) mine = std::min(mine, static_cast<double>(x[i][d]));
            lo[d] = static_cast<Real>(comm_.min(mine));
        }
        for (std::size_t i = 0; i < s.particles.size(); ++i) r_max = std::max(r_max, r[i]);
        r_max = static_cast<Real>(comm_.max(static_cast<double>(r_max)));
        const double h = sim_.stages().sort_cell(r_max);
        for (std::size_t i = 0; i < s.particles.size(); ++i) keys_[i] = {Sim::pipeline_type::sort_code(x[i], lo, h), id[i]};
    }

    /// What an exchange that keeps the history in the lists remembers of the particles before it.
    struct lists_before {
        std::vector<order_key> keys;
        std::vector<char> owned;
    };

    /// From the owned particles alone: sends each to the ranks whose slab it is near, puts the
    /// whole in the serial order, rebuilds the lists and fills their history from `known` (and,
    /// with `before`, from the lists, which are still those of the particles before).
    void build_ghosts_and_lists(histories known, bool count_traffic, const lists_before* before = nullptr) {
        state& s = sim_.run_state();
        owned_ = s.particles.size();
        const auto ranks = static_cast<std::size_t>(comm_.size());
        std::vector<std::vector<char>> out(ranks);
        {
            const auto x = std::as_const(s.particles).template get<field::position>();
            for (std::size_t i = 0; i < owned_; ++i) {
                const double c = static_cast<double>(x[i][where_.axis]);
                for (int r = 0; r < comm_.size(); ++r)
                    if (r != comm_.rank() && slabs_.near(r, c, width_)) pack_particle(out[static_cast<std::size_t>(r)], s.particles, i);
            }
        }
        if (count_traffic)
            for (const auto& bytes : out) traffic_.exchange_bytes += bytes.size();
        const auto in = comm_.exchange(out);
        for (std::size_t from = 0; from < ranks; ++from) {
            reader r{in[from]};
            while (!r.done()) {
                keys_.push_back(unpack_particle(r, s.particles));
                owner_.push_back(static_cast<int>(from));
            }
        }
        order(s.particles, keys_, &owner_);
        if (before) {
            carry_history(s, known, *before);
        } else {
            // Fresh lists: the history comes from `known`, not from lists in another numbering.
            s.pairs = pair_list{};
            s.wall_contacts = pair_list{};
            s.pair_history.clear();
            s.wall_history.clear();
            sim_.stages().rebuild_neighbors(s);
            fill_history(s, known, owner_, comm_.rank());
        }
        unlist_ghost_contacts(s);
        send_.assign(ranks, {});
        receive_.assign(ranks, {});
        const auto x = std::as_const(s.particles).template get<field::position>();
        for (std::size_t i = 0; i < s.particles.size(); ++i) {
            if (owner_[i] != comm_.rank()) {
                receive_[static_cast<std::size_t>(owner_[i])].push_back(static_cast<std::uint32_t>(i));
                continue;
            }
            const double c = static_cast<double>(x[i][where_.axis]);
            for (int r = 0; r < comm_.size(); ++r)
                if (r != comm_.rank() && slabs_.near(r, c, width_)) send_[static_cast<std::size_t>(r)].push_back(static_cast<std::uint32_t>(i));
        }
    }

    /// New lists whose history comes from the old ones, renumbered: the particles held before
    /// and after have the same keys, in the same order on both sides, so a merge of the two key
    /// sequences is the renumbering. A remapped entry is exact where the particle it is owned for
    /// now was owned here before too (this rank evaluated the contact). A particle owned now that
    /// was not (a migrant) takes its contacts' history from `arrived`, which its old owner sent.
    /// Contacts with no owned particle are left as they are: unlist_ghost_contacts drops them next.
    void carry_history(state& s, const histories& arrived, const lists_before& before) {
        const int me = comm_.rank();
        index_map map(before.keys.size(), removed_index);
        std::vector<char> owned_before(keys_.size(), 0);
        for (std::size_t a = 0, b = 0; a < before.keys.size() && b < keys_.size();) {
            if (before.keys[a] < keys_[b]) {
                ++a;
            } else if (keys_[b] < before.keys[a]) {
                ++b;
            } else {
                map[a] = static_cast<std::uint32_t>(b);
                owned_before[b] = before.owned[a];
                ++a;
                ++b;
            }
        }
        sim_.stages().rebuild_neighbors(s, map);
        if constexpr (Sim::has_history) {
            const auto id = s.particles.template get<field::id>();
            auto migrant = [&](std::size_t i) { return owner_[i] == me && !owned_before[i]; };
            for (std::size_t i = 0; i < s.pairs.particle_count(); ++i)
                for (std::uint32_t k = s.pairs.offsets[i]; k < s.pairs.offsets[i + 1]; ++k) {
                    const std::uint32_t j = s.pairs.neighbors[k];
                    if (!migrant(i) && !migrant(j)) continue;
                    history_type& h = s.pair_history[k];
                    h = zero_value<history_type>();
                    seen_from_first(arrived, id[i], id[j], h);
                }
            for (std::size_t i = 0; i < s.wall_contacts.particle_count(); ++i) {
                if (!migrant(i)) continue;
                for (std::uint32_t k = s.wall_contacts.offsets[i]; k < s.wall_contacts.offsets[i + 1]; ++k) {
                    s.wall_history[k] = zero_value<history_type>();
                    if (const history_type* e = arrived.walls.find(id[i], s.wall_contacts.neighbors[k])) s.wall_history[k] = *e;
                }
            }
        } else {
            (void)arrived;
        }
    }

    /// The history of each listed contact that has an owned particle (`owner[i] == me`), from
    /// `known`: a pair recorded from its other particle is mirrored.
    static void fill_history(state& s, const histories& known, const std::vector<int>& owner, int me) {
        if constexpr (Sim::has_history) {
            const auto id = s.particles.template get<field::id>();
            for (std::size_t i = 0; i < s.pairs.particle_count(); ++i)
                for (std::uint32_t k = s.pairs.offsets[i]; k < s.pairs.offsets[i + 1]; ++k) {
                    const std::uint32_t j = s.pairs.neighbors[k];
                    if (owner[i] != me && owner[j] != me) continue;
                    seen_from_first(known, id[i], id[j], s.pair_history[k]);
                }
            for (std::size_t i = 0; i < s.wall_contacts.particle_count(); ++i) {
                if (owner[i] != me) continue;
                for (std::uint32_t k = s.wall_contacts.offsets[i]; k < s.wall_contacts.offsets[i + 1]; ++k)
                    if (const history_type* h = known.walls.find(id[i], s.wall_contacts.neighbors[k])) s.wall_history[k] = *h;
            }
        } else {
            (void)s;
            (void)known;
            (void)owner;
            (void)me;
        }
    }

    /// Sends the owned particles' kinematics to the ranks that hold them as ghosts (the same
    /// particles in the same order as at the last exchange) and takes the ghosts' from their owners.
    void forward() {
        state& s = sim_.run_state();
        const auto ranks = static_cast<std::size_t>(comm_.size());
        auto x = s.particles.template get<field::position>();
        auto v = s.particles.template get<field::velocity>();
        forward_out_.resize(ranks);
        forward_in_.resize(ranks);
        for (std::size_t r = 0; r < ranks; ++r) {
            std::vector<char>& out = forward_out_[r];
            out.clear();
            for (const std::uint32_t i : send_[r]) {
                put(out, x[i]);
                put(out, v[i]);
                if constexpr (Sim::rotating) put(out, s.particles.template get<field::angular_velocity>()[i]);
            }
            traffic_.forward_bytes += out.size();
            forward_in_[r].resize(receive_[r].size() * forward_bytes_per_particle);
        }
        ++traffic_.forwards;
        comm_.swap_known(forward_out_, forward_in_);
        const auto& in = forward_in_;
        for (std::size_t r = 0; r < ranks; ++r) {
            reader b{in[r]};
            for (const std::uint32_t i : receive_[r]) {
                x[i] = b.template get<vector>();
                v[i] = b.template get<vector>();
                if constexpr (Sim::rotating)
                    s.particles.template get<field::angular_velocity>()[i] = b.template get<typename Sim::spin>();
            }
        }
    }

    /// Drops from the lists the contacts that no owned particle takes part in: pairs of two
    /// ghosts and the walls of ghosts. A ghost's force is cleared after each evaluation and the
    /// history of such a contact is never read, so they were
    /// evaluated for nothing: in the 2-rank silo, ghosts are 3 % of a rank's particles. The rows
    /// stay, empty, so that the lists still cover every particle; an owned particle's contacts
    /// keep their order, so its force sums keep their order and their bits.
    void unlist_ghost_contacts(state& s) const {
        const int me = comm_.rank();
        auto keep_where = [&](pair_list& list, std::vector<history_type>& history, auto&& kept) {
            std::uint32_t out = 0, begin = list.offsets[0];
            for (std::size_t i = 0; i + 1 < list.offsets.size(); ++i) {
                const std::uint32_t end = list.offsets[i + 1];
                for (std::uint32_t k = begin; k < end; ++k) {
                    if (!kept(i, list.neighbors[k])) continue;
                    list.neighbors[out] = list.neighbors[k];
                    if constexpr (Sim::has_history) history[out] = history[k];
                    ++out;
                }
                list.offsets[i + 1] = out;
                begin = end;
            }
            list.neighbors.resize(out);
            if constexpr (Sim::has_history) history.resize(out);
        };
        keep_where(s.pairs, s.pair_history,
                   [&](std::size_t i, std::uint32_t j) { return owner_[i] == me || owner_[j] == me; });
        keep_where(s.wall_contacts, s.wall_history, [&](std::size_t i, std::uint32_t) { return owner_[i] == me; });
    }

    /// A ghost's force is incomplete (its partners beyond the shell are missing); it moves by
    /// none, and the next forward() puts it where its owner moved it.
    /// The ghosts are the particles forward() updates (receive_), a few per cent of the store.
    void clear_ghost_forces() {
        state& s = sim_.run_state();
        auto f = s.particles.template get<field::force>();
        for (const auto& ghosts : receive_)
            for (const std::uint32_t i : ghosts) {
                f[i] = vector::Zero();
                if constexpr (Sim::rotating) s.particles.template get<field::torque>()[i] = zero_value<typename Sim::spin>();
            }
    }

    Sim sim_;
    communicator comm_;
    decomposition where_;
    slabs slabs_;
    double width_ = 0;
    double largest_radius_ = 0;
    std::vector<order_key> keys_;
    std::vector<int> owner_;
    std::size_t owned_ = 0;
    std::uint64_t total_ = 0;
    std::vector<std::vector<std::uint32_t>> send_, receive_;
    /// What forward() sends of a particle: its position, velocity and (if it spins) angular velocity.
    static constexpr std::size_t forward_bytes_per_particle =
        2 * sizeof(vector) + (Sim::rotating ? sizeof(typename Sim::spin) : 0);
    std::vector<std::vector<char>> forward_out_, forward_in_;
    traffic traffic_;
    /// Spheres were added since the last step.
    bool added_ = false;
    /// The id of the first sphere added since the last placement check.
    std::optional<std::uint64_t> unchecked_;
    /// The owner of a removed particle, until the exchange drops it with the ghosts.
    static constexpr int removed_owner = -1;
};

} // namespace talus::mpi
