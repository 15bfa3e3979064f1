// Contact history (the tangential spring of a frictional contact) must follow its pair through
// every neighbour-list rebuild and through the renumbering that removing particles causes.
#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <span>
#include <vector>

#include "talus/talus.hpp"

using namespace talus;
using namespace talus::literals;

// ---- remap_history ------------------------------------------------------------------------------

namespace {

/// A history table with its list, remapped as the pipeline does (core/pair_history.hpp).
template <class H>
struct table {
    std::vector<H> values_;
    execution ex{};
    void remap(const pair_list& before, const pair_list& after, const index_map& map = {},
               row_entries entries = row_entries::particles) {
        remap_history(values_, before, after, map, entries, ex);
    }
    H& operator[](std::size_t k) { return values_[k]; }
    std::size_t size() const { return values_.size(); }
    const std::vector<H>& values() const { return values_; }
};

pair_list make_list(const std::vector<std::vector<std::uint32_t>>& rows) {
    pair_list p;
    p.clear(rows.size());
    for (const auto& row : rows) {
        p.neighbors.insert(p.neighbors.end(), row.begin(), row.end());
        p.offsets.push_back(static_cast<std::uint32_t>(p.neighbors.size()));
    }
    return p;
}

/// A value that names its pair, so a misplaced entry is recognisable.
double tag(std::uint32_t i, std::uint32_t j) { return 1000.0 * i + j + 0.5; }

void fill_tags(table<double>& h, const pair_list& p) {
    for (std::size_t i = 0; i < p.particle_count(); ++i)
        for (std::uint32_t k = p.offsets[i]; k < p.offsets[i + 1]; ++k)
            h[k] = tag(static_cast<std::uint32_t>(i), p.neighbors[k]);
}

std::optional<std::size_t> slot(const pair_list& p, std::size_t i, std::size_t j) {
    if (i > j) std::swap(i, j);
    if (i >= p.particle_count()) return std::nullopt;
    for (std::uint32_t k = p.offsets[i]; k < p.offsets[i + 1]; ++k)
        if (p.neighbors[k] == j) return k;
    return std::nullopt;
}

} // namespace

TEST_CASE("remap: a fresh table is all zeros, sized to the new list") {
    table<double> h;
    const pair_list a = make_list({{1, 2}, {2}, {}});
    h.remap(pair_list{}, a);
    REQUIRE(h.size() == 3);
    for (double v : h.values()) CHECK(v == 0.0);
}

TEST_CASE("remap: surviving pairs keep their values, new pairs start at zero, dropped pairs vanish") {
    table<double> h;
    const pair_list before = make_list({{1, 3, 4}, {2, 4}, {3}, {}, {}});
    h.remap(pair_list{}, before);
    fill_tags(h, before);
    // (0,3) and (1,4) drop out; (0,2), (2,4) and (3,4) appear; (0,1), (0,4), (1,2), (2,3) stay.
    const pair_list after = make_list({{1, 2, 4}, {2}, {3, 4}, {4}, {}});
    h.remap(before, after);
    REQUIRE(h.size() == after.size());
    CHECK(h[*slot(after, 0, 1)] == tag(0, 1));
    CHECK(h[*slot(after, 0, 4)] == tag(0, 4));
    CHECK(h[*slot(after, 1, 2)] == tag(1, 2));
    CHECK(h[*slot(after, 2, 3)] == tag(2, 3));
    CHECK(h[*slot(after, 0, 2)] == 0.0);
    CHECK(h[*slot(after, 2, 4)] == 0.0);
    CHECK(h[*slot(after, 3, 4)] == 0.0);
}

TEST_CASE("remap: an identical list is the identity; an emptied list empties the table") {
    table<vec<double, 3>> h;
    const pair_list p = make_list({{1, 2}, {2}, {}});
    h.remap(pair_list{}, p);
    for (std::size_t k = 0; k < h.size(); ++k) h[k] = vec<double, 3>(double(k), 2.0 * double(k), -1.0);
    const auto saved = h.values();
    h.remap(p, p);
    CHECK(h.values() == saved);
    h.remap(p, make_list({{}, {}, {}}));
    CHECK(h.size() == 0);
}

TEST_CASE("remap: particles added at the end keep the old pairs' values") {
    table<double> h;
    const pair_list before = make_list({{1}, {2}, {}});
    h.remap(pair_list{}, before);
    fill_tags(h, before);
    // Two particles appended (3, 4), each touching an old one.
    const pair_list after = make_list({{1, 3}, {2}, {4}, {}, {}});
    h.remap(before, after);
    CHECK(h[*slot(after, 0, 1)] == tag(0, 1));
    CHECK(h[*slot(after, 1, 2)] == tag(1, 2));
    CHECK(h[*slot(after, 0, 3)] == 0.0);
    CHECK(h[*slot(after, 2, 4)] == 0.0);
}

TEST_CASE("remap with index_map: removing particles renumbers the survivors' pairs") {
    // Six particles; remove 0 and 3. Survivors 1, 2, 4, 5 become 0, 1, 2, 3.
    table<double> h;
    const pair_list before = make_list({{1, 3, 5}, {2, 3, 5}, {4}, {4, 5}, {5}, {}});
    h.remap(pair_list{}, before);
    fill_tags(h, before);
    const std::vector<std::uint32_t> map{removed_index, 0, 1, removed_index, 2, 3};
    // The new list, built on the compacted set: old (1,2)->(0,1), (1,5)->(0,3), (2,4)->(1,2),
    // (4,5)->(2,3), plus a new pair (0,2) = old (1,4).
    const pair_list after = make_list({{1, 2, 3}, {2}, {3}, {}});
    h.remap(before, after, map);
    REQUIRE(h.size() == after.size());
    CHECK(h[*slot(after, 0, 1)] == tag(1, 2));
    CHECK(h[*slot(after, 0, 3)] == tag(1, 5));
    CHECK(h[*slot(after, 1, 2)] == tag(2, 4));
    CHECK(h[*slot(after, 2, 3)] == tag(4, 5));
    CHECK(h[*slot(after, 0, 2)] == 0.0);
}

TEST_CASE("remap of wall contacts: rows are renumbered, the wall ids in them are not") {
    // Four particles, walls 0..2; particle 1 is removed. Rows hold wall ids.
    table<double> h;
    const pair_list before = make_list({{0, 2}, {1}, {2}, {0, 1}});
    h.remap(pair_list{}, before, {}, row_entries::walls);
    fill_tags(h, before);
    const std::vector<std::uint32_t> map{0, removed_index, 1, 2};
    // Old particle 3 keeps wall 1 and leaves wall 0; old particle 2 gains wall 0.
    const pair_list after = make_list({{0, 2}, {0, 2}, {1}});
    h.remap(before, after, map, row_entries::walls);
    CHECK(h[*slot(after, 0, 0)] == tag(0, 0));
    CHECK(h[after.offsets[0] + 1] == tag(0, 2));
    CHECK(h[after.offsets[1]] == 0.0);       // old 2 with wall 0: new
    CHECK(h[after.offsets[1] + 1] == tag(2, 2));
    CHECK(h[after.offsets[2]] == tag(3, 1)); // old 3 with wall 1
}

TEST_CASE("remap on several threads gives the single-thread table") {
    // A large random list, remapped with particles removed, on 1 and on 3 threads.
    std::vector<std::vector<std::uint32_t>> rows(3000);
    std::uint64_t seed = 12345;
    auto next = [&] { return seed = seed * 6364136223846793005ull + 1442695040888963407ull; };
    for (std::uint32_t i = 0; i < rows.size(); ++i)
        for (std::uint32_t j = i + 1; j < rows.size() && rows[i].size() < 6; j += 1 + static_cast<std::uint32_t>(next() >> 61))
            rows[i].push_back(j);
    const pair_list before = make_list(rows);
    std::vector<std::uint32_t> map(rows.size());
    std::uint32_t kept = 0;
    for (std::size_t i = 0; i < map.size(); ++i) map[i] = (next() >> 62) == 0 ? removed_index : kept++;
    std::vector<std::vector<std::uint32_t>> new_rows(kept);
    for (std::size_t i = 0; i < rows.size(); ++i) {
        if (map[i] == removed_index) continue;
        for (const std::uint32_t j : rows[i])
            if (map[j] != removed_index && (next() >> 63) == 0) new_rows[map[i]].push_back(map[j]);
    }
    const pair_list after = make_list(new_rows);
    table<double> one, three;
    one.remap(pair_list{}, before);
    fill_tags(one, before);
    three.values_ = one.values_;
    three.ex.threads = 3;
    three.ex.min_parallel_items = 1;
    one.remap(before, after, map);
    three.remap(before, after, map);
    CHECK(one.values() == three.values());
    std::size_t carried = 0;
    for (double v : one.values()) carried += v != 0.0;
    CHECK(carried > 100);
}

// ---- through a running simulation ---------------------------------------------------------------

namespace {

/// A sphere A resting in the groove between two spheres B1, B2 that sit on a frictional floor
/// between two frictionless side walls, under gravity tilted by 20 degrees: a tangential load on
/// every contact. Below them (lower indices) two bystanders fall side by side, 0.1 mm apart, high
/// above: never touching, but listed by a Verlet list with a large skin, so that the history of
/// the groove's contacts sits at different slots in different lists.
template <class Sim>
struct groove {
    static constexpr int D = Sim::dimension;
    static constexpr double radius = 1e-3;
    std::size_t first = 0; ///< index of B1; B2 and A follow

    static typename Sim::settings settings(double friction) {
        typename Sim::settings s;
        s.particle_material = {5.0_MPa, 0.25, 2500.0_kg_per_m3};
        s.particle_particle = {0.5, friction};
        s.time_step = 5.0_us;
        return s;
    }

    static units::length_vector<D> at(double horizontal, double vertical) {
        units::length_vector<D> p{};
        p[0] = units::length::from_value(horizontal);
        p[D - 1] = units::length::from_value(vertical);
        return p;
    }

    static gravity tilted() {
        const double theta = 20.0 * std::numbers::pi / 180.0;
        gravity g{9.81_m_per_s2};
        g.direction = {std::sin(theta), 0, 0};
        g.direction[D - 1] = -std::cos(theta);
        return g;
    }

    void build(Sim& sim, double floor_friction, bool bystanders = true) {
        const double R = radius;
        std::array<double, D> n{};
        n[0] = 1;
        sim.add_wall(plane<double, D>::through(at(0, 0), n), material::rigid(), {0.5, 0.0});
        n[0] = -1;
        sim.add_wall(plane<double, D>::through(at(4 * R, 0), n), material::rigid(), {0.5, 0.0});
        n = {};
        n[D - 1] = 1;
        sim.add_wall(plane<double, D>::through(at(0, 0), n), material::rigid(), {0.5, floor_friction});
        if (bystanders) {
            sim.add_sphere({at(0.5 * R, 30 * R), units::length::from_value(0.4 * R)});
            sim.add_sphere({at(1.4 * R, 30 * R), units::length::from_value(0.4 * R)});
        }
        first = sim.particle_count();
        sim.add_sphere({at(R, R), units::length::from_value(R)});
        sim.add_sphere({at(3 * R, R), units::length::from_value(R)});
        sim.add_sphere({at(2 * R, R + std::sqrt(3.0) * R), units::length::from_value(R)});
    }
};

/// The tangential spring of pair (i, j), zero if the pair is not listed.
template <class Sim>
vec<double, Sim::dimension> spring(const Sim& sim, std::size_t i, std::size_t j) {
    const auto k = slot(sim.pairs(), i, j);
    if (!k) return vec<double, Sim::dimension>::Zero();
    return sim.history()[*k];
}

template <int D, class Neighbor>
using groove_sim = simulation<dim<D>, double, hertz_mindlin, Neighbor, velocity_verlet, boundary_set<plane>, gravity>;

/// Everything that must be identical between two runs: positions, spins, and the three springs.
template <int D>
struct snapshot {
    std::vector<vec<double, D>> x;
    std::vector<angular<double, D>> w;
    std::array<vec<double, D>, 3> springs; ///< B1-B2, B1-A, B2-A
};

template <class Sim>
snapshot<Sim::dimension> take(const Sim& sim, std::size_t first) {
    const auto x = sim.particles().template get<field::position>();
    const auto w = sim.particles().template get<field::angular_velocity>();
    return {{x.begin(), x.end()},
            {w.begin(), w.end()},
            {spring(sim, first, first + 1), spring(sim, first, first + 2), spring(sim, first + 1, first + 2)}};
}

template <int D>
bool same(const snapshot<D>& a, const snapshot<D>& b) {
    return a.x == b.x && a.w == b.w && a.springs == b.springs;
}

/// |F_t| / (mu F_n) of the contact (i, j) as it stands (1 when it slides), from the law itself,
/// evaluated on a copy of the spring with dt = 0 so that nothing advances.
template <class Sim>
double friction_use(const Sim& sim, std::size_t i, std::size_t j, double friction) {
    constexpr int D = Sim::dimension;
    const auto& x = sim.particles().template get<field::position>();
    const auto& v = sim.particles().template get<field::velocity>();
    const auto& w = sim.particles().template get<field::angular_velocity>();
    const auto& r = sim.particles().template get<field::radius>();
    const auto& m = sim.particles().template get<field::mass>();
    const vec<double, D> d = x[i] - x[j];
    const double dist = d.norm(), overlap = r[i] + r[j] - dist;
    if (!(overlap > 0)) return 0;
    const vec<double, D> n = d / dist;
    const double arm_i = r[i] - 0.5 * overlap, arm_j = r[j] - 0.5 * overlap;
    const vec<double, D> rel = v[i] - v[j] - cross(angular<double, D>(arm_i * w[i] + arm_j * w[j]), n);
    const contact_kinematics<double, D> kin{n, overlap, rel, r[i] * r[j] / (r[i] + r[j]), m[i] * m[j] / (m[i] + m[j])};
    const material& mat = sim.config().particle_material;
    const auto params = sim.config().contact_law.template pair_params<double>(mat, mat, sim.config().particle_particle);
    vec<double, D> xi = spring(sim, i, j);
    const contact_force<double, D> f = hertz_mindlin::evaluate(params, kin, xi, 0.0);
    const double fn = (f.force - f.tangential).dot(n);
    return fn > 0 ? f.tangential.norm() / (friction * fn) : 0;
}

} // namespace

TEST_CASE_TEMPLATE_DEFINE("tangential springs survive rebuilds: tiny-skin Verlet, brute force and cell list "
                          "give bitwise the large-skin history",
                          Dim, springs_survive_rebuilds) {
    constexpr int D = Dim::value;
    for (const double friction : {0.5, 0.05}) {
        INFO("friction " << friction);
        using big_t = groove_sim<D, verlet_list<cell_list>>;
        using brute_t = groove_sim<D, brute_force>;
        using cells_t = groove_sim<D, cell_list>;
        using tiny_brute_t = groove_sim<D, verlet_list<brute_force>>;
        auto big_settings = groove<big_t>::settings(friction);
        big_settings.neighbor_search.skin = 0.5_mm; // stale only as the bystanders fall, every 0.25 mm
        auto tiny_settings = groove<big_t>::settings(friction);
        tiny_settings.neighbor_search.skin = units::length::from_value(1e-12);
        auto tiny_brute_settings = groove<tiny_brute_t>::settings(friction);
        tiny_brute_settings.neighbor_search.skin = units::length::from_value(1e-12);
        big_t big(big_settings, groove<big_t>::tilted());
        big_t tiny(tiny_settings, groove<big_t>::tilted());
        brute_t brute(groove<brute_t>::settings(friction), groove<brute_t>::tilted());
        cells_t cells(groove<cells_t>::settings(friction), groove<cells_t>::tilted());
        tiny_brute_t tiny_brute(tiny_brute_settings, groove<tiny_brute_t>::tilted());
        groove<big_t> g;
        g.build(big, 0.5);
        g.build(tiny, 0.5);
        groove<brute_t>{}.build(brute, 0.5);
        groove<cells_t>{}.build(cells, 0.5);
        groove<tiny_brute_t>{}.build(tiny_brute, 0.5);
        const std::size_t b1 = g.first, b2 = b1 + 1, a = b1 + 2;

        const int steps = 10000;
        int differing = 0, rebuilding_steps = 0, big_rebuilds = 0;
        double max_spring = 0, max_use = 0;
        const auto start = tiny.particles().template get<field::position>();
        std::vector<vec<double, D>> previous(start.begin(), start.end());
        std::vector<vec<double, D>> big_reference = previous;
        for (int k = 0; k < steps; ++k) {
            big.step();
            tiny.step();
            brute.step();
            cells.step();
            tiny_brute.step();
            const auto reference = take(big, b1);
            differing += !same(reference, take(tiny, b1)) + !same(reference, take(brute, b1)) +
                         !same(reference, take(cells, b1)) + !same(reference, take(tiny_brute, b1));
            // A step in which some particle moved by more than the skin is a step that rebuilt.
            const auto& x = tiny.particles().template get<field::position>();
            double moved = 0;
            for (std::size_t i = 0; i < x.size(); ++i) moved = std::max(moved, (x[i] - previous[i]).norm());
            rebuilding_steps += moved > 1e-12;
            previous.assign(x.begin(), x.end());
            // The large skin's rule, replayed: rebuilt when some particle strays 0.25 mm from the last build.
            double strayed = 0;
            for (std::size_t i = 0; i < x.size(); ++i) strayed = std::max(strayed, (x[i] - big_reference[i]).norm());
            if (strayed > 0.25e-3) {
                ++big_rebuilds;
                big_reference.assign(x.begin(), x.end());
            }
            for (const auto& s : reference.springs) max_spring = std::max(max_spring, s.norm());
            max_use = std::max(max_use, friction_use(big, b1, a, friction));
        }
        // The large-skin list also holds the bystanders' pair, so the groove's entries sit at other slots.
        CHECK(slot(big.pairs(), 0, 1).has_value());
        CHECK(!slot(brute.pairs(), 0, 1).has_value());
        CHECK(*slot(big.pairs(), b1, a) != *slot(brute.pairs(), b1, a));
        // The contacts held throughout and carry a real tangential load.
        const double use_1 = friction_use(big, b1, a, friction), use_2 = friction_use(big, b2, a, friction),
                     use_12 = friction_use(big, b1, b2, friction);
        std::printf("%dD, mu %.2f: %d of %d steps rebuilt the tiny-skin list, about %d the large-skin one; |xi| "
                    "max %.3g m; |F_t|/(mu F_n) at the end B1-A %.3f, B2-A %.3f, B1-B2 %.3f, largest B1-A %.3f; "
                    "runs differing from the large-skin run: %d\n",
                    D, friction, rebuilding_steps, steps, big_rebuilds, max_spring, use_1, use_2, use_12, max_use,
                    differing);
        // With mu = 0.05 the contact slides on the way to rest: the capped spring is carried too.
        if (friction < 0.1) CHECK(max_use > 0.999);
        CHECK(max_use <= 1.0 + 1e-12);
        CHECK(rebuilding_steps > steps / 2);
        CHECK(max_spring > 1e-9);
        CHECK(std::max({use_1, use_2, use_12}) > 0.05);
        CHECK(differing == 0);
        // The groove is at rest after 50 ms (the bystanders are still falling).
        const auto& v = big.particles().template get<field::velocity>();
        double groove_speed = 0;
        for (std::size_t i = b1; i <= a; ++i) groove_speed = std::max(groove_speed, v[i].norm());
        std::printf("  max speed in the groove after %d steps: %.3g m/s\n", steps, groove_speed);
        CHECK(groove_speed < 1e-4);
    }
}
TEST_CASE_TEMPLATE_INVOKE(springs_survive_rebuilds, std::integral_constant<int, 2>, std::integral_constant<int, 3>);

TEST_CASE_TEMPLATE_DEFINE("remove_if keeps the springs of the surviving contacts bitwise, and the run goes on as if "
                          "the removed particles had never been there (1e-8 R, 1e-5 |xi|)",
                          Dim, remove_keeps_springs) {
    constexpr int D = Dim::value;
    using sim_t = groove_sim<D, verlet_list<cell_list>>;
    auto s = groove<sim_t>::settings(0.5);
    s.neighbor_search.skin = 0.05_mm;
    // With bystanders 0 and 1 (free-falling, touching nothing), and without them.
    sim_t with(s, groove<sim_t>::tilted());
    sim_t without(s, groove<sim_t>::tilted());
    groove<sim_t> gw, go;
    gw.build(with, 0.5, true);
    go.build(without, 0.5, false);
    REQUIRE(gw.first == 2);
    REQUIRE(go.first == 0);

    with.run_steps(2000);
    without.run_steps(2000);
    const auto before = take(with, gw.first);
    CHECK(before.springs == take(without, go.first).springs);
    CHECK(before.springs[1].norm() > 0);

    // Remove the bystander with the lowest index: every surviving index shifts down by one.
    CHECK(with.remove_if([](std::size_t i) { return i == 0; }) == 1);
    const auto after = take(with, gw.first - 1);
    CHECK(after.springs == before.springs);
    // Remove the other one too: now the groove is numbered as in the run that never had bystanders.
    CHECK(with.remove_if([](std::size_t i) { return i == 0; }) == 1);
    CHECK(with.particle_count() == without.particle_count());
    CHECK(take(with, 0).springs == before.springs);

    // Bitwise while remove_if keeps the last step's forces. The bounds also admit a remove_if that has
    // them re-evaluated: that first half kick sees the full-step velocity in the dashpots, where the
    // undisturbed run used the half-step one (1.2e-9 R and 7e-6 |xi| here).
    double position_deviation = 0, spring_deviation = 0;
    for (int k = 0; k < 1000; ++k) {
        with.step();
        without.step();
        const auto p = take(with, 0), q = take(without, 0);
        for (std::size_t i = 0; i < p.x.size(); ++i)
            position_deviation = std::max(position_deviation, (p.x[i] - q.x[i]).norm() / groove<sim_t>::radius);
        for (std::size_t c = 0; c < 3; ++c)
            spring_deviation = std::max(spring_deviation, (p.springs[c] - q.springs[c]).norm() / q.springs[1].norm());
    }
    std::printf("%dD: over 1000 steps after the removal, max position deviation %.3g R, max spring deviation "
                "%.3g |xi|\n", D, position_deviation, spring_deviation);
    // One extra v_t dt in every spring (the error this guards against) gives 5e-7 R and 7e-2 |xi| here.
    CHECK(position_deviation < 1e-8);
    CHECK(spring_deviation < 1e-5);
}
TEST_CASE_TEMPLATE_INVOKE(remove_keeps_springs, std::integral_constant<int, 2>, std::integral_constant<int, 3>);

TEST_CASE("remove_if of a touching particle drops only its own contacts' springs") {
    using sim_t = groove_sim<2, brute_force>;
    sim_t sim(groove<sim_t>::settings(0.5), groove<sim_t>::tilted());
    groove<sim_t> g;
    g.build(sim, 0.5, false);
    sim.run_steps(2000);
    const auto b1_b2 = spring(sim, 0, 1);
    REQUIRE(b1_b2.norm() > 0);
    // Remove A (index 2), the top sphere: B1-B2 keeps its spring, and there is no pair left with A.
    CHECK(sim.remove_if([](std::size_t i) { return i == 2; }) == 1);
    CHECK(spring(sim, 0, 1) == b1_b2);
    CHECK(sim.pairs().size() == 1);
}

TEST_CASE_TEMPLATE_DEFINE("re-evaluating forces after structure_changed() does not stretch the springs "
                          "(relative 2e-2 over 500 consecutive changes)",
                          Dim, refresh_keeps_springs) {
    constexpr int D = Dim::value;
    using sim_t = groove_sim<D, verlet_list<cell_list>>;
    auto s = groove<sim_t>::settings(0.5);
    s.neighbor_search.skin = 0.05_mm;
    sim_t touched(s, groove<sim_t>::tilted()), untouched(s, groove<sim_t>::tilted());
    groove<sim_t>{}.build(touched, 0.5, false);
    groove<sim_t>{}.build(untouched, 0.5, false);
    touched.run_steps(1000);
    untouched.run_steps(1000);
    double spring_deviation = 0;
    for (int k = 0; k < 500; ++k) {
        touched.structure_changed(); // what every add_sphere and remove_if does
        touched.step();
        untouched.step();
        const auto p = take(touched, 0), q = take(untouched, 0);
        for (std::size_t c = 0; c < 3; ++c)
            spring_deviation = std::max(spring_deviation, (p.springs[c] - q.springs[c]).norm() / q.springs[1].norm());
    }
    std::printf("%dD: 500 forced re-evaluations: max spring deviation %.3g |xi|\n", D, spring_deviation);
    // Each re-evaluation sees the full-step velocity in the dashpots where the undisturbed run used
    // the half-step one: 4.7e-3 over 500 changes, in the still-vibrating groove. Advancing the springs
    // by v_t dt at every re-evaluation, as step() once did, gives 2.2.
    CHECK(spring_deviation < 2e-2);
}
TEST_CASE_TEMPLATE_INVOKE(refresh_keeps_springs, std::integral_constant<int, 2>, std::integral_constant<int, 3>);
