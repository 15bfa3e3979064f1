// Bad input gets a clear error naming the parameter and its allowed range. tests/test_time_step.cpp
// covers E, nu, e, mu, radius, density and dt; this file adds non-finite values of each, the
// placement checks (initial overlaps, particles outside the walls), the robustness settings and
// the silo scene's geometry (an outlet wider than the floor, an obstacle overlapping a wall).
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>

#include "../examples/silo_obstacle/silo.hpp"
#include "support/thrown_by.hpp"
#include "support/bead_settings.hpp"
#include "talus/talus.hpp"

using namespace talus;
using namespace talus::literals;

namespace {

using sim_t = simulation<dim<3>, double, hertz_mindlin, verlet_list<cell_list>, velocity_verlet,
                         boundary_set<plane, slotted_plane, cylinder>, gravity>;
using sim2_t = simulation<dim<2>, double, hertz_mindlin, brute_force, velocity_verlet,
                          boundary_set<plane, slotted_plane, cylinder>, gravity>;

const double not_a_number = std::numeric_limits<double>::quiet_NaN();
const double inf = std::numeric_limits<double>::infinity();

using talus::testing::thrown_by;

void check_says(const invalid_parameter& e, const std::string& parameter, const std::string& words) {
    CHECK(e.parameter() == parameter);
    const std::string m = e.what();
    CHECK_MESSAGE(m.find(parameter) != std::string::npos, m);
    CHECK_MESSAGE(m.find(words) != std::string::npos, m, " should say: ", words);
}

units::length_vector<3> at(double x_mm, double y_mm, double z_mm) {
    return {units::length::from_value(x_mm * 1e-3), units::length::from_value(y_mm * 1e-3),
            units::length::from_value(z_mm * 1e-3)};
}

} // namespace

TEST_CASE("non-finite materials, interactions, time steps, positions and velocities are refused by name") {
    auto settings_with = [](auto change) {
        return [change] {
            auto s = testing::bead_settings<sim_t>(5.0_us, 0.1_mm);
            change(s);
            sim_t sim(s, gravity{});
        };
    };
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.particle_material.youngs_modulus = units::pressure::from_value(not_a_number); })),
               "particle_material.youngs_modulus", "expected > 0 Pa");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.particle_material.youngs_modulus = units::pressure::from_value(inf); })),
               "particle_material.youngs_modulus", "only walls may be rigid");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.particle_material.poisson_ratio = not_a_number; })),
               "particle_material.poisson_ratio", "expected -1 < nu < 0.5");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.particle_material.density = units::mass_density::from_value(not_a_number); })),
               "particle_material.density", "finite and > 0 kg/m^3");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.particle_particle.restitution = not_a_number; })),
               "particle_particle.restitution", "expected 0 < e <= 1");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.particle_particle.friction = inf; })),
               "particle_particle.friction", "finite and >= 0");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.time_step = units::time::from_value(not_a_number); })),
               "time_step", "finite and > 0 s");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.max_rayleigh_fraction = not_a_number; })),
               "max_rayleigh_fraction", "0 < fraction <= 1");

    sim_t sim(testing::bead_settings<sim_t>(5.0_us, 0.1_mm), gravity{});
    check_says(thrown_by([&] { sim.add_sphere({at(not_a_number, 0, 0), 1.0_mm}); }), "sphere.position[0]", "expected finite");
    check_says(thrown_by([&] { sim.add_sphere({at(0, 0, 0), 1.0_mm, {0.0_m_per_s, units::velocity::from_value(inf), 0.0_m_per_s}}); }),
               "sphere.velocity[1]", "expected finite");
    check_says(thrown_by([&] { sim.add_sphere({at(0, 0, 0), units::length::from_value(not_a_number)}); }), "sphere.radius",
               "finite and > 0 m");
    check_says(thrown_by([&] { sim.add_sphere({at(0, 0, 0), 1.0_mm, {}, {}, units::mass_density::from_value(inf)}); }),
               "sphere.density", "finite and > 0 kg/m^3");
    CHECK(sim.particle_count() == 0);
}

TEST_CASE("the robustness settings are validated: tolerances > 0 (>= 0 for overlaps), a domain with lower < upper") {
    auto settings_with = [](auto change) {
        return [change] {
            auto s = testing::bead_settings<sim_t>(5.0_us, 0.1_mm);
            change(s);
            sim_t sim(s, gravity{});
        };
    };
    for (double v : {-0.1, not_a_number})
        check_says(thrown_by(settings_with([v](sim_t::settings& s) { s.initial_overlap_tolerance = v; })),
                   "initial_overlap_tolerance", "expected >= 0");
    for (double v : {0.0, -1.0, not_a_number})
        check_says(thrown_by(settings_with([v](sim_t::settings& s) { s.max_step_fraction = v; })), "max_step_fraction",
                   "expected > 0");
    for (double v : {0.0, not_a_number})
        check_says(thrown_by(settings_with([v](sim_t::settings& s) { s.position_resolution_fraction = v; })),
                   "position_resolution_fraction", "expected > 0");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.domain = sim_t::domain_box{at(0, 0, 0), at(1, 0, 1)}; })),
               "domain.upper[1]", "> domain.lower[1] = 0 m");
    check_says(thrown_by(settings_with([](sim_t::settings& s) { s.domain = sim_t::domain_box{at(-inf, 0, 0), at(1, 1, 1)}; })),
               "domain.lower[0]", "expected finite");
    CHECK_NOTHROW(settings_with([](sim_t::settings& s) {
        s.initial_overlap_tolerance = inf;
        s.max_step_fraction = inf;
        s.position_resolution_fraction = inf;
    })());
}

TEST_CASE("initial overlaps beyond initial_overlap_tolerance (5 % of the smaller radius) are refused before the "
          "first step, naming both particles, the overlap and the tolerance") {
    sim_t sim(testing::bead_settings<sim_t>(5.0_us, 0.1_mm), gravity{});
    sim.add_sphere({at(0, 0, 5), 1.0_mm});
    sim.add_sphere({at(10, 0, 5), 0.5_mm});
    // 0.1 mm overlap on a 0.5 mm smaller radius: 20 %.
    sim.add_sphere({at(11.4, 0, 5), 1.0_mm});
    const invalid_parameter e = thrown_by([&] { sim.step(); });
    check_says(e, "sphere.position", "particle 1 (id 1) and particle 2 (id 2) overlap by 0.0001 m = 20 % of the smaller radius");
    check_says(e, "sphere.position", "expected overlaps <= 5 % of the radius (initial_overlap_tolerance = 0.05)");
    CHECK(sim.step_count() == 0);
    // Still refused: the scene is unchanged.
    CHECK_THROWS_AS(sim.step(), invalid_parameter);
    // Moved to a 4 % overlap (0.02 mm), it runs.
    sim.particles().get<field::position>()[2][0] = 11.48e-3;
    sim.structure_changed();
    CHECK_NOTHROW(sim.run_steps(2));

    SUBCASE("a raised tolerance allows more") {
        auto s = testing::bead_settings<sim_t>(5.0_us, 0.1_mm);
        s.initial_overlap_tolerance = 0.25;
        sim_t loose(s, gravity{});
        loose.add_sphere({at(10, 0, 5), 0.5_mm});
        loose.add_sphere({at(11.4, 0, 5), 1.0_mm});
        CHECK_NOTHROW(loose.step());
    }
    SUBCASE("many overlaps: the first five are named and the rest counted") {
        auto s = testing::bead_settings<sim_t>(5.0_us, 0.1_mm);
        sim_t crowded(s, gravity{});
        for (int k = 0; k < 8; ++k) crowded.add_sphere({at(1.5 * k, 0, 5), 1.0_mm});
        const std::string m = thrown_by([&] { crowded.step(); }).what();
        CHECK_MESSAGE(m.find("7 initial overlaps") != std::string::npos, m);
        CHECK_MESSAGE(m.find("and 2 more") != std::string::npos, m);
    }
}

TEST_CASE("a sphere added during a run is checked against the others; the run's own overlaps (here 40 % in an "
          "impact) are not placement errors") {
    sim_t sim(testing::bead_settings<sim_t>(5.0_us, 0.1_mm), gravity{0.0_m_per_s2});
    sim.add_sphere({at(0, 0, 5), 1.0_mm, {5.0_m_per_s, 0.0_m_per_s, 0.0_m_per_s}});
    sim.add_sphere({at(2.1, 0, 5), 1.0_mm, {-5.0_m_per_s, 0.0_m_per_s, 0.0_m_per_s}});
    double overlap = 0;
    while (overlap < 0.4e-3) {
        sim.step();
        overlap = 2e-3 - (sim.position(1)[0] - sim.position(0)[0]).value();
        REQUIRE(sim.step_count() < 1000);
    }
    sim.add_sphere({at(20, 0, 5), 1.0_mm});
    CHECK_NOTHROW(sim.step());
    sim.add_sphere({at(21.5, 0, 5), 1.0_mm});
    const std::string m = thrown_by([&] { sim.step(); }).what();
    CHECK_MESSAGE(m.find("particle 2 (id 2) and particle 3 (id 3) overlap by 0.0005 m = 50 %") != std::string::npos, m);
}

TEST_CASE("a sphere overlapping a wall beyond the tolerance, or outside the walls, is refused naming the wall") {
    sim_t sim(testing::bead_settings<sim_t>(5.0_us, 0.1_mm), gravity{});
    sim.add_wall(plane<double, 3>::through(at(0, 0, 0), {0, 0, 1}), material::rigid(), {0.8, 0.3});
    sim.add_wall(cylinder<double, 3>::make(at(0, 0, 10), 2.0_mm, 1), material::rigid(), {0.8, 0.3});
    SUBCASE("0.2 mm into the floor: 20 %") {
        sim.add_sphere({at(5, 0, 0.8), 1.0_mm});
        check_says(thrown_by([&] { sim.step(); }), "sphere.position",
                   "particle 0 (id 0) overlaps wall 0 by 0.0002 m = 20 % of its radius");
    }
    SUBCASE("centre below the floor") {
        sim.add_sphere({at(5, 0, -0.5), 1.0_mm});
        check_says(thrown_by([&] { sim.step(); }), "sphere.position",
                   "particle 0 (id 0) lies outside wall 0: its centre is 0.0005 m beyond the wall's surface");
    }
    SUBCASE("centre inside the obstacle") {
        sim.add_sphere({at(0.5, 0, 10), 1.0_mm});
        check_says(thrown_by([&] { sim.step(); }), "sphere.position", "particle 0 (id 0) lies outside wall 1");
    }
    SUBCASE("resting on the floor within the tolerance runs") {
        sim.add_sphere({at(5, 0, 0.97), 1.0_mm});
        CHECK_NOTHROW(sim.run_steps(3));
    }
}

TEST_CASE("a disc below a floor over the open outlet is not outside the floor; beside the outlet it is") {
    sim2_t sim(testing::bead_settings<sim2_t>(5.0_us, 0.1_mm), gravity{});
    sim.add_wall(slotted_plane<double, 2>::with_slot(1, 0.0_m, 0, 0.0_m, 5.0_mm, true), material::rigid(), {0.8, 0.3});
    sim.add_sphere({{0.0_m, -3.0_mm}, 0.5_mm});
    CHECK_NOTHROW(sim.step());
    sim.add_sphere({{10.0_mm, -3.0_mm}, 0.5_mm});
    check_says(thrown_by([&] { sim.step(); }), "sphere.position", "particle 1 (id 1) lies outside wall 0");
}

TEST_CASE("silo geometry: an outlet as wide as the floor, an obstacle overlapping a side wall or the floor, or not "
          "buried, is refused naming the option and its range") {
    silo::config c;
    c.width = 100.0_mm;
    c.fill_height = 150.0_mm;
    CHECK_NOTHROW(c.validate());
    auto refused = [](silo::config bad, const std::string& option, const std::string& range) {
        check_says(thrown_by([&] { bad.validate(); }), option, range);
    };
    SUBCASE("outlet") {
        for (double D : {100.0, 120.0}) {
            silo::config bad = c;
            bad.outlet = units::length::from_value(D * 1e-3);
            refused(bad, "--outlet", "expected 0 < D < silo width 100 mm");
        }
        silo::config zero = c;
        zero.outlet = 0.0_mm;
        refused(zero, "--outlet", "expected 0 < D < silo width 100 mm");
        silo::config fine = c;
        fine.outlet = 99.0_mm;
        CHECK_NOTHROW(fine.validate());
    }
    SUBCASE("an obstacle as wide as the silo touches both side walls; wider overlaps them") {
        c.obstacle_gap = 10.0_mm;
        for (double D : {100.0, 101.0, 150.0}) {
            silo::config bad = c;
            bad.obstacle_diameter = units::length::from_value(D * 1e-3);
            bad.fill_height = 300.0_mm;
            refused(bad, "--obstacle-diameter", "the obstacle would overlap a side wall");
        }
        silo::config fine = c;
        fine.obstacle_diameter = 99.0_mm;
        fine.fill_height = 300.0_mm;
        CHECK_NOTHROW(fine.validate());
    }
    SUBCASE("an obstacle touching or below the floor") {
        c.obstacle_diameter = 20.0_mm;
        for (double h : {0.0, -1.0}) {
            silo::config bad = c;
            bad.obstacle_gap = units::length::from_value(h * 1e-3);
            refused(bad, "--obstacle-gap", "the obstacle would overlap the floor");
        }
    }
    SUBCASE("an obstacle reaching above the fill") {
        c.obstacle_diameter = 20.0_mm;
        c.obstacle_gap = 131.0_mm;
        refused(c, "--obstacle-gap", "the obstacle must be buried");
    }
    SUBCASE("the scene refuses a bad config before building anything") {
        silo::config bad = c;
        bad.outlet = 200.0_mm;
        CHECK_THROWS_AS(silo::scene<2>{bad}, invalid_parameter);
    }
}
