// Periodic boundaries (dim<D, periodic<Axes...>>, core/space.hpp): minimum-image forces, the
// searches across the boundary, wrapped positions, history across a wrap, insertion and the
// placement check seeing images, the small-box error, restarts and threads. docs/walls-and-meshes.md
// ("Periodic boundaries") states the model; docs/validation.md lists these checks.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "support/bead_settings.hpp"
#include "support/periodic_bed.hpp"
#include "support/thrown_by.hpp"
#include "talus/talus.hpp"

using namespace talus;
using namespace talus::literals;

namespace {

using open_3d = simulation<dim<3>, double, hertz_mindlin, verlet_list<cell_list>, velocity_verlet, boundary_set<plane>,
                           gravity>;
using cube_3d = simulation<dim<3, periodic<0, 1, 2>>, double, hertz_mindlin, verlet_list<cell_list>, velocity_verlet,
                           boundary_set<plane>, gravity>;
using testing::evaluated_pair;
using testing::make_bed;
using testing::slab_3d;
using strip_3d = simulation<dim<3, periodic<0>>, double, hertz_mindlin, verlet_list<cell_list>, velocity_verlet,
                            boundary_set<plane>, gravity>;

// ---- free when unused ---------------------------------------------------------------------------

static_assert(std::is_same_v<dim<3>, dim<3, open_space>>);
static_assert(std::is_empty_v<open_box<double, 3>> && std::is_empty_v<open_space>);
// A periodic space adds no particle field, and open space has no wrap stage to declare one.
static_assert(std::is_same_v<open_3d::fields, cube_3d::fields>);
static_assert(open_3d::pipeline_type::wrap_access::fields::size == 0);
static_assert(!open_3d::periodic && cube_3d::periodic);
// The pipeline of open space holds no box; a periodic one holds exactly its box.
static_assert(sizeof(cube_3d::pipeline_type) == sizeof(open_3d::pipeline_type) + sizeof(periodic_box<double, 3, 0, 1, 2>));
static_assert(periodic_box<double, 3, 0, 2>::wraps(0) && !periodic_box<double, 3, 0, 2>::wraps(1) &&
              periodic_box<double, 3, 0, 2>::wraps(2));

using testing::metres;

template <class Sim>
std::optional<std::size_t> pair_slot(const Sim& sim, std::uint32_t i, std::uint32_t j) {
    const auto row = sim.pairs().row(i);
    const auto at = std::find(row.begin(), row.end(), j);
    if (at == row.end()) return std::nullopt;
    return sim.pairs().offsets[i] + static_cast<std::size_t>(at - row.begin());
}

} // namespace

TEST_CASE("a pair across a periodic corner gets bit for bit the force, torque, history and energy of the same pair "
          "inside the box, and of that pair in open space") {
    // Dyadic coordinates: the image shift by the 1 m box is exact, so the displacement is the
    // same bits, and so must everything that follows from it be.
    const vec<double, 3> across_a{0.984375, 0.984375, 0.5}, across_b{0.015625, 0.015625, 0.484375};
    const vec<double, 3> inside_a{0.484375, 0.484375, 0.5}, inside_b{0.515625, 0.515625, 0.484375};
    auto s = testing::bead_settings<cube_3d>(1.0_us, 1.0_mm);
    s.space = {{0.0_m, 0.0_m, 0.0_m}, {1.0_m, 1.0_m, 1.0_m}};
    const cube_3d across = evaluated_pair<cube_3d>(s, across_a, across_b);
    const cube_3d inside = evaluated_pair<cube_3d>(s, inside_a, inside_b);
    const open_3d open = evaluated_pair<open_3d>(testing::bead_settings<open_3d>(1.0_us, 1.0_mm), inside_a, inside_b);
    REQUIRE(pair_slot(across, 0, 1).has_value());
    REQUIRE(pair_slot(inside, 0, 1).has_value());
    REQUIRE(pair_slot(open, 0, 1).has_value());
    const auto f = across.particles().get<field::force>();
    const auto t = across.particles().get<field::torque>();
    CHECK(f[0].norm() > 0);
    CHECK(t[0].norm() > 0);
    CHECK(across.history()[*pair_slot(across, 0, 1)].norm() > 0);
    for (std::size_t i = 0; i < 2; ++i) {
        CHECK(f[i] == inside.particles().get<field::force>()[i]);
        CHECK(f[i] == open.particles().get<field::force>()[i]);
        CHECK(t[i] == inside.particles().get<field::torque>()[i]);
        CHECK(t[i] == open.particles().get<field::torque>()[i]);
    }
    CHECK(across.history()[*pair_slot(across, 0, 1)] == open.history()[*pair_slot(open, 0, 1)]);
    CHECK(across.elastic_energy().value() > 0);
    CHECK(across.elastic_energy().value() == open.elastic_energy().value());
    // The contact-output helper: the minimum-image displacement.
    CHECK(across.space().displacement(across_a, across_b) == (inside_a - inside_b));
}

TEST_CASE("in 2D, a disc pair across the periodic y boundary gets bit for bit the force and torque of the pair "
          "inside") {
    using periodic_2d = simulation<dim<2, periodic<1>>, double, hertz_mindlin, cell_list, velocity_verlet,
                                   boundary_set<plane>, gravity>;
    auto evaluated = [](double y_a, double y_b) {
        auto s = testing::bead_settings<periodic_2d>(1.0_us);
        s.space = {{0.0_m}, {1.0_m}};
        periodic_2d sim(s, gravity{});
        sim.add_sphere({{0.25_m, units::length::from_value(y_a)}, 35.0_mm, {0.1_m_per_s, 0.3_m_per_s}, 2.0_rad_per_s});
        sim.add_sphere({{0.28125_m, units::length::from_value(y_b)}, 35.0_mm, {0.0_m_per_s, -0.2_m_per_s}, -1.0_rad_per_s});
        sim.stages().rebuild_neighbors(sim.run_state());
        sim.stages().compute_forces(sim.run_state());
        return sim;
    };
    const periodic_2d across = evaluated(0.984375, 0.03125), inside = evaluated(0.484375, 0.53125);
    for (std::size_t i = 0; i < 2; ++i) {
        CHECK(across.particles().get<field::force>()[i].norm() > 0);
        CHECK(across.particles().get<field::force>()[i] == inside.particles().get<field::force>()[i]);
        CHECK(across.particles().get<field::torque>()[i] == inside.particles().get<field::torque>()[i]);
    }
}

TEST_CASE("cell_list and verlet_list across periodic axes find exactly brute force's pairs, with fewer cells per axis "
          "than the search spans and with more") {
    std::mt19937_64 rng(7);
    for (const double length : {2.3e-3, 2.9e-3, 7.0e-3}) {
        INFO("box length " << length << " m");
        // Cut-off 2 r_max + skin = 1.1 mm, cells at least half that wide: 4, 5 and 12 cells along the
        // periodic axes. The search spans 2 cells either side: with 4 it visits every cell once
        // (fewer than 5), with 5 the span reaches every cell once through the wrap.
        periodic_box<double, 3, 0, 2> box(periodic<0, 2>{{0.0_m, units::length::from_value(-1e-3)},
                                                         {units::length::from_value(length), units::length::from_value(length - 1e-3)}});
        std::vector<vec<double, 3>> x;
        std::vector<double> r;
        for (int k = 0; k < 300; ++k) {
            x.push_back({length * uniform01(rng), 5e-3 * uniform01(rng), length * uniform01(rng) - 1e-3});
            r.push_back(0.3e-3 + 0.2e-3 * uniform01(rng));
        }
        const double skin = 0.1e-3;
        pair_list brute, cells, verlet;
        brute_force::engine<double, 3>::build_with_skin(x, r, skin, brute, execution{}, box);
        cell_list::engine<double, 3> c;
        c.build_with_skin(x, r, skin, cells, execution{}, box);
        verlet_list<cell_list> v;
        v.skin = units::length::from_value(skin);
        verlet_list<cell_list>::engine<double, 3> ve(v);
        ve.build(x, r, verlet, execution{}, box);
        std::size_t across = 0;
        for (std::size_t i = 0; i < x.size(); ++i)
            for (const std::uint32_t j : brute.row(i)) across += std::abs(x[i][0] - x[j][0]) > 0.5 * length;
        std::printf("periodic box %.1f mm: %zu candidate pairs, %zu of them across x's boundary\n", 1e3 * length,
                    brute.neighbors.size(), across);
        CHECK(across > 0);
        CHECK(cells.offsets == brute.offsets);
        CHECK(cells.neighbors == brute.neighbors);
        CHECK(verlet.offsets == brute.offsets);
        CHECK(verlet.neighbors == brute.neighbors);
        // Crossing the boundary by a tenth of the skin is a step of a tenth of the skin, not a box length.
        x[0][0] = 1e-6;
        ve.build(x, r, verlet, execution{}, box);
        x[0][0] = length - 0.1 * skin + 1e-6;
        CHECK(!ve.needs_rebuild(x, execution{}, box));
        CHECK(ve.needs_rebuild(x, execution{}));
    }
}

TEST_CASE("an oblique collision that crosses the periodic boundary keeps its tangential history: the run matches "
          "an unwrapped one") {
    // Two 5 mm beads moving at ~1 m/s along x meet obliquely (0.2 m/s apart in y, sliding by
    // 0.1 m/s in x); both cross x = 0.1 m during the ~2 ms contact.
    auto make = []<class Sim>() {
        auto s = testing::bead_settings<Sim>(2.0_us, 0.2_mm);
        if constexpr (Sim::periodic) s.space = {{0.0_m}, {0.1_m}};
        Sim sim(s, gravity{});
        sim.add_sphere({metres({0.099, 0.045, 0.05}), 5.0_mm, {1.0_m_per_s, 0.1_m_per_s, 0.0_m_per_s}});
        sim.add_sphere({metres({0.0995, 0.0549, 0.05}), 5.0_mm, {0.9_m_per_s, -0.1_m_per_s, 0.0_m_per_s}});
        return sim;
    };
    strip_3d wrapped = make.template operator()<strip_3d>();
    open_3d unwrapped = make.template operator()<open_3d>();
    int wraps_in_contact = 0, steps_in_contact = 0;
    double worst_velocity = 0, worst_spin = 0, worst_history = 0, worst_position = 0, largest_history = 0;
    for (int k = 0; k < 2000; ++k) {
        const double before = wrapped.particles().get<field::position>()[0][0] +
                              wrapped.particles().get<field::position>()[1][0];
        wrapped.step();
        unwrapped.step();
        const auto xw = wrapped.particles().get<field::position>();
        const auto xu = unwrapped.particles().get<field::position>();
        const auto slot_w = pair_slot(wrapped, 0, 1), slot_u = pair_slot(unwrapped, 0, 1);
        REQUIRE(slot_w.has_value() == slot_u.has_value());
        const bool touching = slot_w && wrapped.history()[*slot_w].norm() > 0;
        steps_in_contact += touching;
        wraps_in_contact += touching && xw[0][0] + xw[1][0] < before;
        for (std::size_t i = 0; i < 2; ++i) {
            vec<double, 3> shifted = xu[i];
            shifted[0] -= 0.1 * std::floor(shifted[0] / 0.1);
            worst_position = std::max(worst_position, (xw[i] - shifted).norm());
            worst_velocity = std::max(worst_velocity, (wrapped.particles().get<field::velocity>()[i] -
                                                       unwrapped.particles().get<field::velocity>()[i]).norm());
            worst_spin = std::max(worst_spin, (wrapped.particles().get<field::angular_velocity>()[i] -
                                               unwrapped.particles().get<field::angular_velocity>()[i]).norm());
        }
        if (slot_w) {
            worst_history = std::max(worst_history, (wrapped.history()[*slot_w] - unwrapped.history()[*slot_u]).norm());
            largest_history = std::max(largest_history, unwrapped.history()[*slot_u].norm());
        }
    }
    const auto w = unwrapped.particles().get<field::angular_velocity>();
    std::printf("oblique collision across the boundary: %d steps in contact, %d wraps while in contact; largest "
                "|xi| %.3g m; worst differences from the unwrapped run: position %.3g m, velocity %.3g m/s, spin "
                "%.3g rad/s, history %.3g m; final spins %.4g, %.4g rad/s\n",
                steps_in_contact, wraps_in_contact, largest_history, worst_position, worst_velocity, worst_spin,
                worst_history, w[0].norm(), w[1].norm());
    CHECK(wraps_in_contact == 2);
    CHECK(steps_in_contact > 100);
    CHECK(w[0].norm() > 1.0); // the tangential force spun them up
    // Tolerances: the wrapped run differs from the unwrapped one by the rounding of x - L.
    CHECK(worst_position < 1e-12);
    CHECK(worst_velocity < 1e-9);
    CHECK(worst_spin < 1e-9 * std::max(1.0, w[0].norm()));
    CHECK(worst_history < 1e-9 * largest_history);
}

namespace {

std::array<double, 3> momentum_of(const slab_3d& sim) {
    std::array<double, 3> p{};
    const auto m = sim.particles().get<field::mass>();
    const auto v = sim.particles().get<field::velocity>();
    for (std::size_t i = 0; i < sim.particle_count(); ++i)
        for (int d = 0; d < 3; ++d) p[static_cast<std::size_t>(d)] += m[i] * v[i][d];
    return p;
}

bool inside_box(const slab_3d& sim) {
    for (const auto& x : sim.particles().get<field::position>())
        for (int d = 0; d < 2; ++d)
            if (!(x[d] >= 0 && x[d] < 6e-3)) return false;
    return true;
}

} // namespace

TEST_CASE("a bed settling under gravity, periodic in x and y on a frictionless floor, conserves momentum along x "
          "and y to round-off and keeps its particles and mass") {
    gravity down;
    down.direction = {0, 0, -1};
    slab_3d bed = make_bed(down, 0.0);
    const std::size_t n = bed.particle_count();
    REQUIRE(n == 150);
    const double mass = bed.total_mass().value();
    const auto p0 = momentum_of(bed);
    double scale = 0; // sum m |v|: the size of the terms the momentum is a sum of
    for (std::size_t i = 0; i < n; ++i)
        scale += bed.particles().get<field::mass>()[i] * bed.particles().get<field::velocity>()[i].norm();
    double drift = 0;
    bool inside = true;
    std::size_t across = 0;
    for (int k = 0; k < 20000; ++k) {
        bed.step();
        const auto p = momentum_of(bed);
        drift = std::max({drift, std::abs(p[0] - p0[0]), std::abs(p[1] - p0[1])});
        inside = inside && inside_box(bed);
    }
    const auto x = bed.particles().get<field::position>();
    const auto r = bed.particles().get<field::radius>();
    for (std::size_t i = 0; i < n; ++i)
        for (const std::uint32_t j : bed.pairs().row(i)) {
            const vec<double, 3> d = bed.space().displacement(x[i], x[j]);
            across += d.norm() < r[i] + r[j] && (x[i] - x[j]).norm() > 3e-3;
        }
    std::printf("periodic bed, 0.1 s: momentum %.3g, %.3g kg m/s; largest change along x, y %.3g kg m/s "
                "(sum m|v| %.3g kg m/s); %zu contacts across the boundary at the end; kinetic energy %.3g J\n",
                p0[0], p0[1], drift, scale, across, bed.kinetic_energy().value());
    CHECK(bed.particle_count() == n);
    CHECK(bed.total_mass().value() == mass);
    CHECK(inside);
    CHECK(across > 0);
    // Tolerance: 1e-12 of sum m|v|: pair forces cancel exactly, each kick rounds once.
    CHECK(drift <= 1e-12 * scale);
    CHECK(std::abs(p0[0]) > 1e3 * 1e-12 * scale); // the bed moves: conservation is not of zero
}

TEST_CASE("a periodic inclined chute on a rough floor flows stably: sheared, accelerating no faster than a "
          "frictionless slide") {
    const double angle = 25.0 * std::numbers::pi / 180;
    gravity down;
    down.direction = {std::sin(angle), 0, -std::cos(angle)};
    slab_3d chute = make_bed(down, 0.5);
    const double t_end = 0.2;
    const int steps = static_cast<int>(std::lround(t_end / 5e-6));
    std::vector<double> travelled(chute.particle_count(), 0.0);
    std::vector<vec<double, 3>> previous(chute.particles().get<field::position>().begin(),
                                         chute.particles().get<field::position>().end());
    bool inside = true;
    for (int k = 0; k < steps; ++k) {
        chute.step();
        const auto x = chute.particles().get<field::position>();
        for (std::size_t i = 0; i < x.size(); ++i) {
            travelled[i] += chute.space().displacement(x[i], previous[i])[0];
            previous[i] = x[i];
        }
        inside = inside && inside_box(chute);
    }
    const auto x = chute.particles().get<field::position>();
    const auto v = chute.particles().get<field::velocity>();
    // Mean downslope velocity of the lowest and highest third of the beads.
    std::vector<std::pair<double, double>> by_height;
    for (std::size_t i = 0; i < x.size(); ++i) by_height.push_back({x[i][2], v[i][0]});
    std::sort(by_height.begin(), by_height.end());
    const std::size_t third = by_height.size() / 3;
    double low = 0, high = 0, mean = 0;
    for (std::size_t k = 0; k < third; ++k) {
        low += by_height[k].second / static_cast<double>(third);
        high += by_height[by_height.size() - 1 - k].second / static_cast<double>(third);
    }
    for (const auto& [z, vx] : by_height) mean += vx / static_cast<double>(by_height.size());
    const double free_slide = 9.81 * std::sin(angle) * t_end + 0.02;
    const double most = *std::max_element(travelled.begin(), travelled.end());
    std::printf("periodic chute at 25 deg, %.2f s: mean v_x %.4g m/s (bottom third %.4g, top third %.4g; "
                "frictionless slide %.4g); the farthest bead travelled %.3g m = %.1f box lengths\n",
                t_end, mean, low, high, free_slide, most, most / 6e-3);
    CHECK(inside);
    CHECK(mean > 0.05);
    CHECK(mean < free_slide);
    CHECK(high > low);
    CHECK(most > 6e-3); // beads crossed the box
}

TEST_CASE("a periodic chute restarted from a state taken after wraps continues bit for bit, and runs bit for bit "
          "the same on 1 and 2 threads") {
    const double angle = 25.0 * std::numbers::pi / 180;
    gravity down;
    down.direction = {std::sin(angle), 0, -std::cos(angle)};
    slab_3d whole = make_bed(down, 0.5, 1, 100);
    slab_3d first = make_bed(down, 0.5, 1, 100);
    slab_3d two = make_bed(down, 0.5, 2, 100);
    const int half = 10000;
    first.run_steps(half);
    const slab_3d::state saved = first.snapshot_state();
    slab_3d resumed = make_bed(down, 0.5, 1, 100, 99); // another bed, replaced by the saved state
    resumed.restore_state(saved);
    std::size_t wraps = 0, wraps_before_save = 0;
    for (int k = 0; k < 2 * half; ++k) {
        if (k == half) wraps_before_save = wraps;
        std::vector<double> before;
        for (const auto& x : whole.particles().get<field::position>()) before.push_back(x[0]);
        whole.step();
        two.step();
        if (k >= half) resumed.step();
        const auto x = whole.particles().get<field::position>();
        // A sort renumbers the particles: compare only across steps that kept the order.
        if ((whole.step_count() - 1) % 100 != 0)
            for (std::size_t i = 0; i < x.size(); ++i) wraps += x[i][0] < before[i] - 3e-3;
    }
    auto same = [](const slab_3d& a, const slab_3d& b) {
        const auto& p = a.particles();
        const auto& q = b.particles();
        bool identical = p.size() == q.size();
        for (std::size_t i = 0; identical && i < p.size(); ++i)
            identical = p.get<field::id>()[i] == q.get<field::id>()[i] &&
                        p.get<field::position>()[i] == q.get<field::position>()[i] &&
                        p.get<field::velocity>()[i] == q.get<field::velocity>()[i] &&
                        p.get<field::angular_velocity>()[i] == q.get<field::angular_velocity>()[i];
        return identical && a.run_state().pair_history == b.run_state().pair_history &&
               a.run_state().wall_history == b.run_state().wall_history;
    };
    std::printf("periodic chute restart: %zu wraps along x in %d steps, %zu before the state was saved; %llu sorts\n",
                wraps, 2 * half, wraps_before_save, static_cast<unsigned long long>(whole.stages().sorts()));
    CHECK(wraps_before_save > 0);
    CHECK(whole.stages().sorts() > 0);
    CHECK(same(whole, resumed));
    CHECK(same(whole, two));
}

TEST_CASE("a periodic box shorter than twice the search's cut-off is refused, naming the axis, its length and "
          "the minimum, also when a larger sphere comes later") {
    auto s = testing::bead_settings<slab_3d>(1.0_us, 0.5_mm);
    s.space = {{0.0_m, 0.0_m}, {20.0_mm, 10.0_mm}};
    slab_3d sim(s, gravity{});
    sim.add_sphere({metres({5e-3, 5e-3, 5e-3}), 1.0_mm}); // minimum 2 (2 mm + 0.5 mm) = 5 mm
    const invalid_parameter e = testing::thrown_by([&] { sim.add_sphere({metres({15e-3, 5e-3, 5e-3}), 3.0_mm}); });
    const std::string m = e.what();
    INFO(m);
    CHECK(m.find("axis 1") != std::string::npos);
    CHECK(m.find("0.01 m") != std::string::npos);
    CHECK(m.find("0.013 m") != std::string::npos);
    CHECK(sim.particle_count() == 1);

    auto bad = s;
    bad.space.upper[0] = 0.0_m;
    CHECK(std::string(testing::thrown_by([&] { (void)slab_3d(bad, gravity{}); }).what()).find("periodic.upper[0] (axis 0)") !=
          std::string::npos);
    // A plane whose normal has a component along a periodic axis.
    const std::string tilted = testing::thrown_by([&] {
                                   sim.add_wall(plane<double, 3>::through(metres({0, 0, 0}), {0.1, 0, 1}),
                                                material::rigid(), interaction{0.5, 0.5});
                               }).what();
    CHECK(tilted.find("normal[0]") != std::string::npos);
    sim.add_wall(plane<double, 3>::through(metres({0, 0, 0}), {0, 0, 1}), material::rigid(), interaction{0.5, 0.5});
}

TEST_CASE("insertion and the placement check see the images across the periodic boundary") {
    auto s = testing::bead_settings<slab_3d>(1.0_us, 0.1_mm);
    s.space = {{0.0_m, 0.0_m}, {10.0_mm, 10.0_mm}};
    slab_3d sim(s, gravity{});
    std::mt19937_64 rng(11);
    auto nowhere = [](const auto&, double) { return false; };
    // A second batch in a box shifted by 3 mm: its spheres beyond x = 10 mm are inside at x - 10 mm,
    // among the first batch's.
    insert_random_sequential(sim, {metres({0, 0, 0}), metres({10e-3, 10e-3, 8e-3})}, 0.4_mm, 0.6_mm, 150, rng, nowhere, 20000);
    insert_random_sequential(sim, {metres({3e-3, 0, 0}), metres({13e-3, 10e-3, 8e-3})}, 0.4_mm, 0.6_mm, 150, rng, nowhere,
                             20000);
    const auto x = sim.particles().get<field::position>();
    const auto r = sim.particles().get<field::radius>();
    double worst = 0;
    std::size_t close_across = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
        for (std::size_t j = i + 1; j < x.size(); ++j) {
            const double gap = sim.space().displacement(x[i], x[j]).norm() - r[i] - r[j];
            worst = std::min(worst, gap);
            close_across += gap < 0.2e-3 && std::abs(x[i][0] - x[j][0]) > 5e-3;
        }
    std::printf("periodic insertion: %zu spheres, deepest overlap %.3g m, %zu pairs within 0.2 mm across x's boundary\n",
                sim.particle_count(), std::max(0.0, -worst), close_across);
    CHECK(sim.particle_count() > 250);
    CHECK(worst >= 0);
    CHECK(close_across > 0);
    // Two spheres 10 % into each other across x = 0.
    slab_3d pair(s, gravity{});
    pair.add_sphere({metres({0.45e-3, 5e-3, 5e-3}), 0.5_mm});
    pair.add_sphere({metres({9.55e-3, 5e-3, 5e-3}), 0.5_mm});
    const std::string m = testing::thrown_by([&] { pair.check_placement(); }).what();
    CHECK(m.find("initial overlap") != std::string::npos);
    CHECK(m.find("20 % of the smaller radius") != std::string::npos);
}

TEST_CASE("positions are wrapped into [lower, upper): after a step, a sphere stated outside the box, and a "
          "position set by hand") {
    auto s = testing::bead_settings<cube_3d>(1.0_us, 0.1_mm);
    s.space = {{-5.0_mm, 0.0_m, 0.0_m}, {5.0_mm, 10.0_mm, 10.0_mm}};
    cube_3d sim(s, gravity{});
    sim.add_sphere({metres({12e-3, -1e-3, 5e-3}), 1.0_mm, {-2.0_m_per_s, 0.0_m_per_s, 0.0_m_per_s}});
    const auto x = sim.particles().get<field::position>();
    CHECK(x[0][0] == doctest::Approx(2e-3).epsilon(1e-12));
    CHECK(x[0][1] == doctest::Approx(9e-3).epsilon(1e-12));
    sim.run_steps(4500); // 9 mm to the left: across x = -5 mm
    CHECK(x[0][0] == doctest::Approx(3e-3).epsilon(1e-9));
    sim.particles().get<field::position>()[0][2] = 10.5e-3; // by hand, beyond z's upper bound
    sim.structure_changed();
    // Falling under the default gravity: the step's drift is (v_z - g dt / 2) dt (velocity Verlet).
    const double v_z = sim.particles().get<field::velocity>()[0][2];
    sim.step();
    CHECK(std::abs(x[0][2] - (0.5e-3 + (v_z - 0.5 * 9.81 * 1e-6) * 1e-6)) < 1e-15);
    periodic_box<double, 3, 0> box(periodic<0>{{0.0_m}, {1.0_m}});
    vec<double, 3> p{-1e-20, 0, 0};
    box.wrap(p);
    CHECK(p[0] == 0.0); // rounding would put it on the upper bound
    p = {std::numeric_limits<double>::quiet_NaN(), 0, 0};
    box.wrap(p);
    CHECK(std::isnan(p[0])); // left for the watchdog
}
