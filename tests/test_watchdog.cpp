// The watchdog: a NaN or Inf in a position, velocity or angular velocity, a particle leaving the
// domain, or one too fast for the time step is detected within one step; the run stops with a
// simulation_error naming the particle (index and id), the step and the quantity; and with
// settings::on_failure the last good state is handed out first.
#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "support/bead_settings.hpp"
#include "support/scene_types.hpp"
#include "talus/talus.hpp"

using namespace talus;
using namespace talus::literals;

namespace {

template <class Real, int D, class Integrator = velocity_verlet, class Neighbor = brute_force>
using scene_t = simulation<dim<D>, Real, hertz_mindlin, Neighbor, Integrator, boundary_set<plane>, gravity>;

template <int D>
units::length_vector<D> at(double x_mm, double up_mm) {
    units::length_vector<D> p{};
    for (auto& c : p) c = 0.0_m;
    p[0] = units::length::from_value(x_mm * 1e-3);
    p[D - 1] = units::length::from_value(up_mm * 1e-3);
    return p;
}

/// Six separate spheres; the first is removed, so that index and id differ (index i has id i + 1).
template <class Sim>
void populate(Sim& sim) {
    for (int k = 0; k < 6; ++k) sim.add_sphere({at<Sim::dimension>(3.0 * k, 5.0), 0.5_mm});
    sim.remove_if([](std::size_t i) { return i == 0; });
}

template <class F>
std::string failure_of(F&& f) {
    try {
        f();
    } catch (const simulation_error& e) {
        return e.what();
    }
    FAIL("expected talus::simulation_error");
    return {};
}

void check_names(const std::string& message, const std::string& step, const std::string& particle,
                 const std::string& quantity) {
    CHECK_MESSAGE(message.find("step " + step + " ") != std::string::npos, message);
    CHECK_MESSAGE(message.find(particle) != std::string::npos, message);
    CHECK_MESSAGE(message.find(quantity) != std::string::npos, message);
}

using talus::testing::d2;
using talus::testing::d3;
using talus::testing::f3;

} // namespace

TEST_CASE_TEMPLATE("watchdog: NaN and Inf in a position, velocity or angular velocity are detected within one "
                   "step, naming the particle (index and id), the step and the quantity",
                   T, d2, d3, f3) {
    using real = typename T::real;
    constexpr int D = T::dim;
    SUBCASE("an infinite position") {
        using sim_t = scene_t<real, D>;
        sim_t sim(testing::bead_settings<sim_t>(10.0_us), gravity{});
        populate(sim);
        sim.run_steps(10);
        sim.particles().template get<field::position>()[2][0] = std::numeric_limits<real>::infinity();
        const std::string m = failure_of([&] { sim.step(); });
        check_names(m, "11", "particle 2 (id 3)", "position[0] = inf m");
    }
    SUBCASE("a zero mass makes the velocity NaN (symplectic Euler: the position is still finite)") {
        using sim_t = scene_t<real, D, symplectic_euler>;
        sim_t sim(testing::bead_settings<sim_t>(10.0_us), gravity{});
        populate(sim);
        sim.run_steps(3);
        sim.particles().template get<field::mass>()[4] = 0;
        const std::string m = failure_of([&] { sim.step(); });
        check_names(m, "4", "particle 4 (id 5)", "velocity[0] = nan m/s");
    }
    SUBCASE("a zero moment of inertia makes the angular velocity NaN") {
        using sim_t = scene_t<real, D>;
        sim_t sim(testing::bead_settings<sim_t>(10.0_us), gravity{});
        populate(sim);
        sim.particles().template get<field::inertia>()[1] = 0;
        const std::string m = failure_of([&] { sim.run_steps(5); });
        check_names(m, "1", "particle 1 (id 2)", D == 2 ? "angular_velocity = nan rad/s" : "angular_velocity[0] = nan rad/s");
    }
    SUBCASE("a NaN position met by the cell list is reported with the step too") {
        using sim_t = scene_t<real, D, velocity_verlet, cell_list>;
        sim_t sim(testing::bead_settings<sim_t>(10.0_us), gravity{});
        populate(sim);
        sim.run_steps(2);
        sim.particles().template get<field::position>()[3][D - 1] = std::numeric_limits<real>::quiet_NaN();
        const std::string m = failure_of([&] { sim.step(); });
        check_names(m, "3", "particle 3", "non-finite position");
    }
}

TEST_CASE_TEMPLATE("watchdog: a particle leaving the domain is detected in the first step it is outside", T, d2, d3,
                   f3) {
    using real = typename T::real;
    constexpr int D = T::dim;
    using sim_t = scene_t<real, D>;
    auto s = testing::bead_settings<sim_t>(10.0_us);
    typename sim_t::domain_box box;
    for (int d = 0; d < D; ++d) {
        box.lower[static_cast<std::size_t>(d)] = -10.0_mm;
        box.upper[static_cast<std::size_t>(d)] = 20.0_mm;
    }
    s.domain = box;
    sim_t sim(s, gravity{0.0_m_per_s2});
    populate(sim);
    // Particle 4 (id 5, at x = 15 mm, the last in the row) moves at +1 m/s: 10 um per step, out of
    // x <= 20 mm after 500 steps.
    sim.particles().template get<field::velocity>()[4][0] = 1;
    std::uint64_t last_inside = 0;
    const std::string m = failure_of([&] {
        for (;;) {
            sim.step();
            last_inside = sim.step_count();
        }
    });
    const double x0 = static_cast<double>(static_cast<real>(15e-3)), dx = static_cast<double>(static_cast<real>(1e-5));
    MESSAGE(m);
    check_names(m, std::to_string(last_inside + 1), "particle 4 (id 5)", "position[0] = 0.02");
    CHECK_MESSAGE(m.find("outside the domain [-0.01, 0.02] m") != std::string::npos, m);
    CHECK(static_cast<double>(last_inside) == doctest::Approx((20e-3 - x0) / dx).epsilon(0.002));
    // Without on_failure the simulation keeps the failing state, for inspection.
    CHECK(sim.position(4)[0].value() > 20e-3);
    CHECK(sim.step_count() == last_inside + 1);
}

TEST_CASE_TEMPLATE("watchdog: with max_step_fraction = 0.5, a sphere too fast for the time step (|v| dt > 0.5 r) "
                   "is refused; by default (off) it is not",
                   T, d2, d3, f3) {
    using sim_t = scene_t<typename T::real, T::dim>;
    auto s = testing::bead_settings<sim_t>(10.0_us);
    s.max_step_fraction = 0.5;
    sim_t sim(s, gravity{0.0_m_per_s2});
    populate(sim);
    // 26 m/s x 10 us = 0.26 mm = 0.52 radii per step.
    sim.particles().template get<field::velocity>()[0][0] = 26;
    const std::string m = failure_of([&] { sim.step(); });
    check_names(m, "1", "particle 0 (id 1)", "0.52 radii per step; expected <= max_step_fraction = 0.5");
    sim_t slower(s, gravity{0.0_m_per_s2});
    populate(slower);
    slower.particles().template get<field::velocity>()[0][0] = 24;
    CHECK_NOTHROW(slower.run_steps(3));
    sim_t unchecked(testing::bead_settings<sim_t>(10.0_us), gravity{0.0_m_per_s2});
    populate(unchecked);
    unchecked.particles().template get<field::velocity>()[0][0] = 26;
    CHECK_NOTHROW(unchecked.run_steps(3));
    // Infinite speeds are caught with the check off too.
    unchecked.particles().template get<field::velocity>()[0][0] = std::numeric_limits<typename T::real>::infinity();
    CHECK_THROWS_AS(unchecked.step(), simulation_error);
}

TEST_CASE("watchdog: with the watchdog off nothing is checked; without a domain, far but finite positions pass") {
    using sim_t = scene_t<double, 3>;
    auto s = testing::bead_settings<sim_t>(10.0_us);
    s.watchdog = false;
    sim_t off(s, gravity{});
    populate(off);
    off.particles().get<field::velocity>()[0][0] = std::nan("");
    CHECK_NOTHROW(off.run_steps(3));
    CHECK(std::isnan(off.position(0)[0].value()));

    sim_t far(testing::bead_settings<sim_t>(10.0_us), gravity{});
    populate(far);
    far.particles().get<field::position>()[0][0] = 1e6;
    far.structure_changed();
    CHECK_NOTHROW(far.run_steps(3));
}

TEST_CASE_TEMPLATE("watchdog: on_failure receives the simulation restored to the state before the failing step, "
                   "before the error is thrown",
                   T, d2, d3, f3) {
    using real = typename T::real;
    constexpr int D = T::dim;
    using sim_t = scene_t<real, D>;
    auto s = testing::bead_settings<sim_t>(10.0_us);
    typename sim_t::state handed;
    std::string handed_message;
    int calls = 0;
    s.on_failure = [&](const sim_t& good, const simulation_error& e) {
        ++calls;
        handed = good.snapshot_state();
        handed_message = e.what();
    };
    sim_t sim(s, gravity{});
    populate(sim);
    sim.run_steps(20);
    // Make the failure arise inside the step: zero inertia, so the spin becomes NaN while the
    // state before the step is still good.
    sim.particles().template get<field::inertia>()[3] = 0;
    const typename sim_t::state before = sim.snapshot_state();
    const std::string m = failure_of([&] { sim.step(); });
    CHECK(calls == 1);
    CHECK(handed_message == m);
    CHECK_MESSAGE(m.find("was restored and handed to on_failure") != std::string::npos, m);
    CHECK(handed.step == 20);
    const auto& xa = handed.particles.template get<field::position>();
    const auto& xb = before.particles.template get<field::position>();
    CHECK(std::memcmp(xa.data(), xb.data(), xa.size() * sizeof(xa[0])) == 0);
    const auto& wa = handed.particles.template get<field::angular_velocity>();
    const auto& wb = before.particles.template get<field::angular_velocity>();
    CHECK(std::memcmp(wa.data(), wb.data(), wa.size() * sizeof(wa[0])) == 0);
    // The simulation itself stays in that state.
    CHECK(sim.step_count() == 20);
    const auto& x = sim.particles().template get<field::position>();
    CHECK(std::memcmp(x.data(), xb.data(), x.size() * sizeof(x[0])) == 0);
}

namespace {

template <class Sim>
Sim crowd(std::size_t count, typename Sim::settings s) {
    Sim sim(s, gravity{0.0_m_per_s2});
    const double side = std::cbrt(static_cast<double>(count) / 0.25 * 4.18879 * 1.25e-10);
    std::array<double, 3> n{};
    for (int axis = 0; axis < 3; ++axis) {
        for (int sign : {1, -1}) {
            n = {0, 0, 0};
            n[static_cast<std::size_t>(axis)] = sign;
            units::length_vector<3> p{0.0_m, 0.0_m, 0.0_m};
            p[static_cast<std::size_t>(axis)] = units::length::from_value(sign > 0 ? 0.0 : side);
            sim.add_wall(plane<double, 3>::through(p, n), material::rigid(), {0.9, 0.3});
        }
    }
    std::mt19937_64 rng(1);
    insertion_box<3> box;
    for (std::size_t d = 0; d < 3; ++d) {
        box.lo[d] = units::length::from_value(0.0);
        box.hi[d] = units::length::from_value(side);
    }
    insert_random_sequential(sim, box, 0.5_mm, 0.5_mm, count, rng, [](const std::array<double, 3>&, double) { return false; },
                             100 * count);
    const auto v = sim.particles().template get<field::velocity>();
    for (auto& vi : v)
        for (int d = 0; d < 3; ++d) vi[d] = 0.5 * (uniform01(rng) - 0.5);
    sim.structure_changed();
    return sim;
}

void measure_overhead(std::size_t count, int rounds) {
    using sim_t = simulation<dim<3>, double, hertz_mindlin, verlet_list<cell_list>, velocity_verlet,
                             boundary_set<plane>, gravity>;
    auto s = testing::bead_settings<sim_t>(10.0_us);
    s.neighbor_search.skin = 0.1_mm;
    auto make = [&](auto change) {
        auto t = s;
        change(t);
        sim_t sim = crowd<sim_t>(count, t);
        sim.run_steps(20);
        return sim;
    };
    std::vector<sim_t> sims;
    sims.push_back(make([](sim_t::settings& t) { t.watchdog = false; }));
    sims.push_back(make([](sim_t::settings&) {}));
    sims.push_back(make([](sim_t::settings& t) {
        t.domain = sim_t::domain_box{{-1.0_m, -1.0_m, -1.0_m}, {1.0_m, 1.0_m, 1.0_m}};
    }));
    sims.push_back(make([](sim_t::settings& t) { t.on_failure = [](const sim_t&, const simulation_error&) {}; }));
    // The four runs are the same trajectory; timing them in turn, and keeping each one's fastest
    // round, cancels most of what other processes on the machine do to the clock.
    std::vector<double> best(sims.size(), std::numeric_limits<double>::infinity());
    for (int round = 0; round < rounds; ++round) {
        for (std::size_t k = 0; k < sims.size(); ++k) {
            const auto t0 = std::chrono::steady_clock::now();
            sims[k].run_steps(5);
            best[k] = std::min(best[k], std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / 5);
        }
    }
    auto rise = [&](std::size_t k) { return 100 * (best[k] / best[0] - 1); };
    MESSAGE(count, " particles, fastest s/step of ", rounds, " rounds: watchdog off ", best[0], ", on ", best[1], " (",
            rise(1), " %), with a domain ", best[2], " (", rise(2), " %), with on_failure (a state copy per step) ",
            best[3], " (", rise(3), " %)");
}

} // namespace

TEST_CASE("watchdog: its cost, measured on 1000 particles (the case of 10 000 runs with --no-skip)") {
    measure_overhead(1000, 10);
}

TEST_CASE("watchdog: its cost on a scene of 10 000 particles" * doctest::skip()) {
    measure_overhead(10000, 40);
}
