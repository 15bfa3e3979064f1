// Wall shapes: the geometry each one's contact() reports (overlap, normal, effective radius), and
// whole simulations against them: particles falling through an open slot and resting on a closed
// one, a sphere resting on a cylinder obstacle and inside a drum at the Hertz static overlap of the
// cylinder's equivalent radius, per-wall materials and interactions, and frictionless walls.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

#include "support/millimetres.hpp"
#include "support/within.hpp"
#include "talus/talus.hpp"

using namespace talus;
using namespace talus::literals;

namespace {

using talus::testing::within;

using talus::testing::geometry_tolerance;
using talus::testing::mm;
using talus::testing::mm_point;

// Overlaps are compared to the tolerance relative to the 1 mm scale of the geometry (an overlap
// near zero has no relative precision); normals and radii to the tolerance itself.
template <class Real, int D>
void check_contact(const wall_contact<Real, D>& c, double overlap, const vec<Real, D>& normal, double radius) {
    const double tol = geometry_tolerance<Real>;
    CHECK(static_cast<double>(c.overlap) == doctest::Approx(overlap).epsilon(tol).scale(1e-3));
    for (int d = 0; d < D; ++d) {
        CAPTURE(d);
        CHECK(static_cast<double>(c.normal[d]) == doctest::Approx(static_cast<double>(normal[d])).epsilon(tol));
    }
    CHECK(static_cast<double>(c.effective_radius) == within(radius, tol));
}

template <class Real, int D>
bool finite(const wall_contact<Real, D>& c) {
    return std::isfinite(c.overlap) && c.normal.allFinite() && std::isfinite(c.effective_radius) &&
           std::abs(c.normal.norm() - Real(1)) < Real(1e-6);
}

template <class Real, int D>
struct config {
    using real = Real;
    static constexpr int dim = D;
};

// The particle material of the simulations: soft enough for microsecond steps of 1 mm spheres.
const material beads{10.0_MPa, 0.3, 2500.0_kg_per_m3};
constexpr double bead_radius = 1e-3;
constexpr double g = 9.81;
double bead_mass() { return 4.0 / 3.0 * std::numbers::pi * bead_radius * bead_radius * bead_radius * 2500.0; }

template <int D, template <class, int> class... Walls>
using hertz_scene = simulation<dim<D>, double, hertz_mindlin, brute_force, velocity_verlet, boundary_set<Walls...>,
                               gravity>;

template <class Sim>
typename Sim::settings bead_settings(units::time dt) {
    typename Sim::settings s;
    s.particle_material = beads;
    s.particle_particle = {0.5, 0.4};
    s.time_step = dt;
    return s;
}

template <class Sim>
typename Sim::sphere bead_at(const units::length_vector<Sim::dimension>& x) {
    typename Sim::sphere p{};
    p.position = x;
    p.radius = units::length::from_value(bead_radius);
    return p;
}

// Static Hertz overlap of a sphere pressed by its weight: m g = (4/3) E* sqrt(R*) delta^(3/2).
double static_overlap(double effective_modulus, double effective_radius) {
    return std::pow(bead_mass() * g / (4.0 / 3.0 * effective_modulus * std::sqrt(effective_radius)), 2.0 / 3.0);
}

template <int D>
std::array<double, D> axis_direction(int axis, double sign = 1) {
    std::array<double, D> n{};
    n[static_cast<std::size_t>(axis)] = sign;
    return n;
}

} // namespace

// ---- plane ------------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("plane: signed distance, overlap r - distance, the unit normal, R* = r (to 1e-12, float 1e-6)", T,
                   config<float, 2>, config<double, 2>, config<float, 3>, config<double, 3>) {
    using Real = typename T::real;
    constexpr int D = T::dim;
    std::array<double, D> tilted{};
    tilted[0] = 3;
    tilted[D - 1] = 4; // not normalised on purpose
    const auto p = plane<Real, D>::through(mm_point<D>({}), tilted);
    CHECK(static_cast<double>(p.normal.norm()) == within(1.0, geometry_tolerance<Real>));
    const vec<Real, D> n = p.normal;
    CHECK(static_cast<double>(n[0]) == within(0.6, geometry_tolerance<Real>));

    std::array<double, D> x{};
    x[0] = 0.6 * 0.7;
    x[D - 1] = 0.8 * 0.7; // 0.7 mm in front of the plane
    CHECK(static_cast<double>(p.distance(mm<Real, D>(x))) == within(0.7e-3, geometry_tolerance<Real>));
    check_contact(p.contact(mm<Real, D>(x), Real(1e-3)), 0.3e-3, n, 1e-3);
    // Far in front: no contact.
    CHECK(p.contact(mm<Real, D>(x), Real(0.5e-3)).overlap < 0);

    SUBCASE("a centre that has crossed the plane is still pushed back along the normal") {
        std::array<double, D> behind{};
        behind[0] = -0.6 * 0.4;
        behind[D - 1] = -0.8 * 0.4;
        const auto c = p.contact(mm<Real, D>(behind), Real(1e-3));
        check_contact(c, 1.4e-3, n, 1e-3);
        CHECK(c.overlap > Real(1e-3)); // more than the radius: the centre is behind the face
    }
    SUBCASE("a zero normal is rejected") {
        try {
            (void)plane<Real, D>::through(mm_point<D>({}), std::array<double, D>{});
            FAIL("expected talus::invalid_parameter");
        } catch (const invalid_parameter& e) {
            CHECK(e.parameter() == "plane.normal");
            CHECK(std::string(e.what()).find("expected a non-zero, finite direction") != std::string::npos);
        }
    }
}

TEST_CASE_TEMPLATE("box_faces: 2 Dim planes ordered -x, +x, ..., inward normals; hi <= lo is rejected", T,
                   config<double, 2>, config<double, 3>, config<float, 3>) {
    using Real = typename T::real;
    constexpr int D = T::dim;
    std::array<double, D> lo{}, hi{};
    for (std::size_t d = 0; d < D; ++d) {
        lo[d] = -1.0 - static_cast<double>(d);
        hi[d] = 2.0 + static_cast<double>(d);
    }
    const auto faces = box_faces<Real, D>(mm_point<D>(lo), mm_point<D>(hi));
    static_assert(std::tuple_size_v<decltype(faces)> == 2 * D);
    const vec<Real, D> inside = mm<Real, D>({});
    for (int d = 0; d < D; ++d) {
        CAPTURE(d);
        const auto& low = faces[static_cast<std::size_t>(2 * d)];
        const auto& high = faces[static_cast<std::size_t>(2 * d + 1)];
        CHECK(low.normal == vec<Real, D>::Unit(d));
        CHECK(high.normal == vec<Real, D>(-vec<Real, D>::Unit(d)));
        CHECK(static_cast<double>(low.distance(inside)) == within(1e-3 * (1.0 + d), geometry_tolerance<Real>));
        CHECK(static_cast<double>(high.distance(inside)) == within(1e-3 * (2.0 + d), geometry_tolerance<Real>));
    }
    for (std::size_t d = 0; d < D; ++d) {
        CAPTURE(d);
        auto bad = hi;
        bad[d] = lo[d]; // hi == lo
        try {
            (void)box_faces<Real, D>(mm_point<D>(lo), mm_point<D>(bad));
            FAIL("expected talus::invalid_parameter");
        } catch (const invalid_parameter& e) {
            CHECK(e.parameter() == "box.hi[" + std::to_string(d) + "]");
            CHECK(std::string(e.what()).find("expected > box.lo[" + std::to_string(d) + "]") != std::string::npos);
        }
        bad[d] = lo[d] - 1; // hi < lo
        CHECK_THROWS_AS(((void)box_faces<Real, D>(mm_point<D>(lo), mm_point<D>(bad))), invalid_parameter);
    }
}

TEST_CASE_TEMPLATE("a sphere cannot tunnel through a plane: centre placed behind it, or crossing it in one step", T,
                   config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    using sim_t = hertz_scene<D, plane>;
    const auto n = axis_direction<D>(0);
    SUBCASE("placed with its centre 0.2 r behind the face") {
        auto s = bead_settings<sim_t>(1.0_us);
        s.initial_overlap_tolerance = 2; // the placement check would refuse this deliberate placement
        s.max_overlap_fraction = std::numeric_limits<double>::infinity(); // and the deep-overlap check its step
        sim_t sim(s, gravity{0.0_m_per_s2});
        sim.add_wall(plane<double, D>::through(mm_point<D>({}), n), material::rigid(), {0.5, 0.4});
        std::array<double, D> x{};
        x[0] = -0.2;
        sim.add_sphere(bead_at<sim_t>(mm_point<D>(x)));
        sim.run_for(1.0_ms);
        CHECK(sim.position(0)[0].value() > bead_radius);
        CHECK(sim.velocity(0)[0].value() > 0);
    }
    SUBCASE("at 50 m/s with 40 us steps its centre crosses the face within one step") {
        std::array<double, D> x{};
        x[0] = 1.1;
        auto p = bead_at<sim_t>(mm_point<D>(x));
        p.velocity[0] = -50.0_m_per_s;
        {
            // By default the deep-overlap check stops the step that goes this deep, naming the wall.
            sim_t checked(bead_settings<sim_t>(40.0_us), gravity{0.0_m_per_s2});
            checked.add_wall(plane<double, D>::through(mm_point<D>({}), n), material::rigid(), {0.5, 0.4});
            checked.add_sphere(p);
            CHECK_THROWS_WITH_AS(checked.step(), doctest::Contains("overlaps wall 0"), simulation_error);
        }
        auto s = bead_settings<sim_t>(40.0_us);
        s.max_overlap_fraction = std::numeric_limits<double>::infinity(); // what the plane does when let
        sim_t sim(s, gravity{0.0_m_per_s2});
        sim.add_wall(plane<double, D>::through(mm_point<D>({}), n), material::rigid(), {0.5, 0.4});
        sim.add_sphere(p);
        sim.step();
        REQUIRE(sim.position(0)[0].value() < 0); // the centre is behind the plane
        sim.run_steps(50);
        CHECK(sim.position(0)[0].value() > bead_radius);
        CHECK(sim.velocity(0)[0].value() > 0);
    }
}

// ---- slotted_plane ------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("slotted_plane: closed, or away from the slot, it is a plane (to 1e-12, float 1e-6)", T,
                   config<float, 2>, config<double, 2>, config<float, 3>, config<double, 3>) {
    using Real = typename T::real;
    constexpr int D = T::dim;
    const int up = D - 1;
    auto floor = slotted_plane<Real, D>::with_slot(up, 0.5_mm, 0, 1.0_mm, 6.0_mm, false);
    const auto flat = plane<Real, D>::through(mm_point<D>([&] {
                                                  std::array<double, D> p{};
                                                  p[static_cast<std::size_t>(up)] = 0.5;
                                                  return p;
                                              }()),
                                              axis_direction<D>(up));
    for (double x : {-10.0, -1.9, 0.0, 1.0, 3.9, 4.5, 12.0}) {
        for (double h : {-0.5, 0.2, 1.2, 3.0}) {
            CAPTURE(x);
            CAPTURE(h);
            std::array<double, D> c{};
            c[0] = x;
            c[static_cast<std::size_t>(up)] = h;
            if constexpr (D == 3) c[1] = 7.0;
            const vec<Real, D> at = mm<Real, D>(c);
            floor.open = false;
            const auto closed = floor.contact(at, Real(1e-3));
            const auto expected = flat.contact(at, Real(1e-3));
            check_contact(closed, static_cast<double>(expected.overlap), expected.normal, 1e-3);
            // Open, a centre outside the slot's span [-2, 4] mm sees the same plane.
            floor.open = true;
            if (x <= -2.0 || x >= 4.0) {
                check_contact(floor.contact(at, Real(1e-3)), static_cast<double>(expected.overlap), expected.normal,
                              1e-3);
            }
        }
    }
}

TEST_CASE_TEMPLATE("slotted_plane, open: over the slot a sphere touches the rim or the side face, with the normal "
                   "from the nearest solid point to the centre (to 1e-12, float 1e-6)",
                   T, config<float, 2>, config<double, 2>, config<float, 3>, config<double, 3>) {
    using Real = typename T::real;
    constexpr int D = T::dim;
    const int up = D - 1;
    // Floor at height 0, slot 6 mm wide centred at x = 0: rims at x = -3 and x = +3 mm. In 3D the
    // slot runs through the whole depth (y), so y never matters.
    const auto floor = slotted_plane<Real, D>::with_slot(up, 0.0_mm, 0, 0.0_mm, 6.0_mm, true);
    const Real r = Real(1e-3);
    for (double depth : {0.0, -4.0, 1e3}) {
        CAPTURE(depth);
        auto at = [&](double x, double h) {
            std::array<double, D> c{};
            c[0] = x;
            c[static_cast<std::size_t>(up)] = h;
            if constexpr (D == 3) c[1] = depth;
            return mm<Real, D>(c);
        };
        auto direction = [&](double x, double h) {
            std::array<double, D> c{};
            c[0] = x;
            c[static_cast<std::size_t>(up)] = h;
            vec<Real, D> v = mm<Real, D>(c);
            return vec<Real, D>(v / v.norm());
        };
        // Over the slot centre, a sphere narrower than the slot falls through: no contact.
        for (double h : {2.0, 0.5, 0.0, -0.5, -5.0}) {
            CAPTURE(h);
            CHECK(floor.contact(at(0, h), r).overlap < 0);
        }
        CHECK(floor.contact(at(1.9, 0.0), r).overlap < 0);
        // Near the right rim the normal points from the rim corner (3, 0) mm to the centre
        // (2.6, 0.3) mm, 0.5 mm away along (-0.4, 0.3)/0.5; likewise at the left rim.
        check_contact(floor.contact(at(2.6, 0.3), r), 0.5e-3, direction(-0.4, 0.3), 1e-3);
        check_contact(floor.contact(at(-2.7, 0.4), r), 0.5e-3, direction(0.3, 0.4), 1e-3);
        // Below the floor level inside the slot the sphere touches the side face, horizontally.
        check_contact(floor.contact(at(2.5, -2.0), r), 0.5e-3, direction(-1, 0), 1e-3);
        check_contact(floor.contact(at(-2.2, -0.1), r), 0.2e-3, direction(1, 0), 1e-3);
        // The contact is continuous across the rim line: rim on one side, flat floor on the other.
        const auto inside = floor.contact(at(3.0 - 1e-6, 0.4), r);
        const auto outside = floor.contact(at(3.0 + 1e-6, 0.4), r);
        CHECK(static_cast<double>(inside.overlap) == within(0.6e-3, 1e-5));
        CHECK(static_cast<double>(outside.overlap) == within(0.6e-3, 1e-5));
        CHECK(static_cast<double>(inside.normal[up]) == doctest::Approx(1.0).epsilon(1e-5));
    }
}

TEST_CASE("slotted_plane: a 3D slot across y spans x, and invalid slots are rejected") {
    const auto floor = slotted_plane<double, 3>::with_slot(2, 0.0_mm, 1, 2.0_mm, 4.0_mm, true);
    // Rims at y = 0 and y = 4 mm, for every x.
    for (double x : {-50.0, 0.0, 3.0}) {
        check_contact(floor.contact(mm<double, 3>({x, 3.6, 0.3}), 1e-3), 0.5e-3, vec<double, 3>(0, -0.8, 0.6),
                      1e-3);
        CHECK(floor.contact(mm<double, 3>({x, 2.0, 0.3}), 1e-3).overlap < 0);
    }
    auto rejects = [](auto make, const std::string& parameter) {
        try {
            make();
            FAIL("expected talus::invalid_parameter");
        } catch (const invalid_parameter& e) {
            CHECK(e.parameter() == parameter);
        }
    };
    rejects([] { (void)slotted_plane<double, 3>::with_slot(3, 0.0_mm, 0, 0.0_mm, 4.0_mm); }, "slotted_plane.axis");
    rejects([] { (void)slotted_plane<double, 3>::with_slot(2, 0.0_mm, 2, 0.0_mm, 4.0_mm); }, "slotted_plane.across");
    rejects([] { (void)slotted_plane<double, 2>::with_slot(1, 0.0_mm, 2, 0.0_mm, 4.0_mm); }, "slotted_plane.across");
    rejects([] { (void)slotted_plane<double, 2>::with_slot(1, 0.0_mm, 0, 0.0_mm, 0.0_mm); }, "slotted_plane.width");
}

TEST_CASE_TEMPLATE("slotted_plane in a simulation: spheres over the open slot fall through, none when it is closed",
                   T, config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    using sim_t = hertz_scene<D, slotted_plane>;
    // A row of spheres (in 3D three rows, spread along the slot) 0.5 mm above a floor with a 6 mm
    // slot at x = 0: those at x = 0 and +-2.5 mm (which hit the rim) are over the slot.
    const std::array<double, 5> row{-6.0, -2.5, 0.0, 2.5, 6.0};
    const std::vector<double> depths = D == 3 ? std::vector<double>{-4.0, 0.0, 4.0} : std::vector<double>{0.0};
    for (bool open : {true, false}) {
        CAPTURE(open);
        sim_t sim(bead_settings<sim_t>(5.0_us), gravity{});
        sim.add_wall(slotted_plane<double, D>::with_slot(D - 1, 0.0_mm, 0, 0.0_mm, 6.0_mm, open), material::rigid(),
                     {0.5, 0.4});
        for (double y : depths) {
            for (double x : row) {
                std::array<double, D> c{};
                c[0] = x;
                c[D - 1] = 1.5;
                if constexpr (D == 3) c[1] = y;
                sim.add_sphere(bead_at<sim_t>(mm_point<D>(c)));
            }
        }
        sim.run_for(60.0_ms);
        std::size_t below = 0, resting = 0;
        for (std::size_t i = 0; i < sim.particle_count(); ++i) {
            const auto x = sim.position(i);
            REQUIRE(std::isfinite(x[D - 1].value()));
            if (x[D - 1].value() < -2 * bead_radius) {
                ++below;
                CHECK(std::abs(x[0].value()) < 3e-3); // it went through the slot, not the floor
            }
            if (std::abs(x[D - 1].value() - bead_radius) < 0.01 * bead_radius) ++resting;
        }
        CHECK(below == (open ? 3 * depths.size() : 0));
        CHECK(resting == (open ? 2 : 5) * depths.size());
    }
}

// ---- cylinder -----------------------------------------------------------------------------------

TEST_CASE_TEMPLATE("cylinder in 2D (a circle): outside and inside contact, R* = sqrt(R' r) (to 1e-12, float 1e-6)",
                   T, float, double) {
    using Real = T;
    const Real r = Real(1e-3);
    SUBCASE("outside: an obstacle of radius 3 mm at (1, 2) mm") {
        const auto c = cylinder<Real, 2>::make(mm_point<2>({1, 2}), 3.0_mm);
        CHECK(c.side == cylinder_side::outside);
        // 3.5 mm from the centre along (0.6, 0.8).
        check_contact(c.contact(mm<Real, 2>({1 + 2.1, 2 + 2.8}), r), 0.5e-3, vec<Real, 2>(0.6, 0.8),
                      std::sqrt(1e-3 * (1e-3 * 3e-3 / 4e-3)));
        CHECK(c.contact(mm<Real, 2>({1, 2 + 4.1}), r).overlap < 0);
    }
    SUBCASE("inside: a drum of radius 10 mm at (1, 2) mm") {
        const auto c = cylinder<Real, 2>::make(mm_point<2>({1, 2}), 10.0_mm, -1, cylinder_side::inside);
        // 9.5 mm below the centre: the wall pushes it up, towards the centre.
        check_contact(c.contact(mm<Real, 2>({1, 2 - 9.5}), r), 0.5e-3, vec<Real, 2>(0, 1),
                      std::sqrt(1e-3 * (1e-3 * 10e-3 / 9e-3)));
        CHECK(c.contact(mm<Real, 2>({1.5, 2.5}), r).overlap < 0);
    }
    SUBCASE("a centre exactly on the axis gives a finite, defined contact") {
        const auto outside = cylinder<Real, 2>::make(mm_point<2>({1, 2}), 3.0_mm);
        const auto inside = cylinder<Real, 2>::make(mm_point<2>({1, 2}), 10.0_mm, -1, cylinder_side::inside);
        const auto a = outside.contact(mm<Real, 2>({1, 2}), r);
        const auto b = inside.contact(mm<Real, 2>({1, 2}), r);
        CHECK(finite(a));
        CHECK(finite(b));
        CHECK(static_cast<double>(a.overlap) == within(4e-3, geometry_tolerance<Real>));
        CHECK(b.overlap < 0);
    }
    SUBCASE("a drum narrower than the sphere still gives a finite R*") {
        const auto tight = cylinder<Real, 2>::make(mm_point<2>({0, 0}), 0.5_mm, -1, cylinder_side::inside);
        CHECK(finite(tight.contact(mm<Real, 2>({0.1, 0}), r)));
    }
}

TEST_CASE_TEMPLATE("cylinder in 3D along x, y and z: the axis coordinate is ignored (to 1e-12, float 1e-6)", T,
                   float, double) {
    using Real = T;
    const Real r = Real(1e-3);
    for (int axis = 0; axis < 3; ++axis) {
        CAPTURE(axis);
        // The two directions across the axis.
        const int u = (axis + 1) % 3, w = (axis + 2) % 3;
        std::array<double, 3> centre{1, 2, 3};
        for (double along : {-20.0, 0.0, 5.0}) {
            CAPTURE(along);
            std::array<double, 3> x = centre;
            x[static_cast<std::size_t>(axis)] = along;
            x[static_cast<std::size_t>(u)] += 0.6 * 3.5;
            x[static_cast<std::size_t>(w)] += 0.8 * 3.5;
            vec<Real, 3> n = vec<Real, 3>::Zero();
            n[u] = Real(0.6);
            n[w] = Real(0.8);
            const auto outside = cylinder<Real, 3>::make(mm_point<3>(centre), 3.0_mm, axis);
            check_contact(outside.contact(mm<Real, 3>(x), r), 0.5e-3, n, std::sqrt(1e-3 * (3e-3 / 4)));
            const auto inside = cylinder<Real, 3>::make(mm_point<3>(centre), 4.0_mm, axis, cylinder_side::inside);
            check_contact(inside.contact(mm<Real, 3>(x), r), 0.5e-3, vec<Real, 3>(-n), std::sqrt(1e-3 * (4e-3 / 3)));
            // On the axis: finite.
            std::array<double, 3> on_axis = centre;
            on_axis[static_cast<std::size_t>(axis)] = along;
            CHECK(finite(outside.contact(mm<Real, 3>(on_axis), r)));
            CHECK(finite(inside.contact(mm<Real, 3>(on_axis), r)));
            CHECK(outside.contact(mm<Real, 3>(on_axis), r).normal[axis] == 0);
        }
    }
    try {
        (void)cylinder<double, 3>::make(mm_point<3>({}), 3.0_mm, 3);
        FAIL("expected talus::invalid_parameter");
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "cylinder.axis");
    }
    try {
        (void)cylinder<double, 2>::make(mm_point<2>({}), 0.0_mm);
        FAIL("expected talus::invalid_parameter");
    } catch (const invalid_parameter& e) {
        CHECK(e.parameter() == "cylinder.radius");
    }
}

namespace {
// A sphere placed on top of (outside) or at the bottom of (inside) a horizontal cylinder of radius
// cyl_radius, just touching it, left to settle under gravity. Returns the settled overlap.
template <int D>
double settled_overlap_on_cylinder(double cyl_radius, cylinder_side side, int axis) {
    using sim_t = hertz_scene<D, cylinder>;
    sim_t sim(bead_settings<sim_t>(5.0_us), gravity{});
    std::array<double, D> centre{};
    if constexpr (D == 3) centre[static_cast<std::size_t>(axis)] = 0.3; // off the origin along the axis
    sim.add_wall(cylinder<double, D>::make(mm_point<D>(centre), units::length::from_value(cyl_radius),
                                           D == 2 ? -1 : axis, side),
                 material::rigid(), {0.3, 0.4});
    std::array<double, D> x{};
    if constexpr (D == 3) x[static_cast<std::size_t>(axis)] = 7.0; // anywhere along the axis
    const double lift = side == cylinder_side::outside ? cyl_radius + bead_radius : -(cyl_radius - bead_radius);
    x[D - 1] = 1e3 * lift;
    sim.add_sphere(bead_at<sim_t>(mm_point<D>(x)));
    sim.run_for(60.0_ms);
    const auto p = sim.particles().template get<field::position>()[0];
    const double height = static_cast<double>(p[D - 1]);
    // Still exactly over the axis: the normal never leans.
    CHECK(p[D == 3 && axis == 0 ? 1 : 0] == 0.0);
    CHECK(sim.velocity(0)[D - 1].value() == doctest::Approx(0).epsilon(1e-9));
    return side == cylinder_side::outside ? cyl_radius + bead_radius - height
                                          : -height - (cyl_radius - bead_radius);
}
} // namespace

TEST_CASE_TEMPLATE("a sphere resting on top of a horizontal cylinder obstacle settles at the Hertz static overlap of "
                   "R* = sqrt(r R'), 1/R' = 1/r + 1/R_c, within 1e-4",
                   T, config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    const double cyl_radius = 3e-3;
    const double effective_radius = std::sqrt(bead_radius * bead_radius * cyl_radius / (bead_radius + cyl_radius));
    const double expected = static_overlap(effective_youngs_modulus(beads, material::rigid()), effective_radius);
    const std::vector<int> axes = D == 3 ? std::vector<int>{0, 1} : std::vector<int>{-1};
    for (int axis : axes) {
        CAPTURE(axis);
        const double measured = settled_overlap_on_cylinder<D>(cyl_radius, cylinder_side::outside, axis);
        MESSAGE(D, "D sphere on a cylinder obstacle (axis ", axis, "): overlap ", measured * 1e9, " nm, expected ",
                expected * 1e9, " nm (a flat floor would give ",
                static_overlap(effective_youngs_modulus(beads, material::rigid()), bead_radius) * 1e9, " nm)");
        CHECK(measured == within(expected, 1e-4));
    }
}

TEST_CASE_TEMPLATE("a sphere at the bottom of a drum settles at the Hertz static overlap of R* = sqrt(r R'), "
                   "1/R' = 1/r - 1/R_c, within 1e-4",
                   T, config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    const double cyl_radius = 2e-3;
    const double effective_radius = std::sqrt(bead_radius * bead_radius * cyl_radius / (cyl_radius - bead_radius));
    const double expected = static_overlap(effective_youngs_modulus(beads, material::rigid()), effective_radius);
    const std::vector<int> axes = D == 3 ? std::vector<int>{0, 1} : std::vector<int>{-1};
    for (int axis : axes) {
        CAPTURE(axis);
        const double measured = settled_overlap_on_cylinder<D>(cyl_radius, cylinder_side::inside, axis);
        MESSAGE(D, "D sphere in a drum (axis ", axis, "): overlap ", measured * 1e9, " nm, expected ", expected * 1e9,
                " nm");
        CHECK(measured == within(expected, 1e-4));
    }
}

// ---- per-wall materials and interactions --------------------------------------------------------

namespace {
// Two spheres fly apart along x, each into its own plane (at x = -10 mm and x = +10 mm). Returns,
// per wall, the rebound ratio -v_after/v_before and the contact duration.
template <int D>
std::array<std::array<double, 2>, 2> two_wall_impacts(const std::array<material, 2>& wall_material,
                                                      const std::array<double, 2>& restitution, double speed) {
    using sim_t = hertz_scene<D, plane>;
    sim_t sim(bead_settings<sim_t>(0.05_us), gravity{0.0_m_per_s2});
    const double wall_x[2] = {-10e-3, 10e-3};
    for (int k = 0; k < 2; ++k) {
        std::array<double, D> at{};
        at[0] = 1e3 * wall_x[k];
        sim.add_wall(plane<double, D>::through(mm_point<D>(at), axis_direction<D>(0, k == 0 ? 1 : -1)),
                     wall_material[static_cast<std::size_t>(k)], {restitution[static_cast<std::size_t>(k)], 0.4});
        at[0] = 1e3 * (wall_x[k] + (k == 0 ? 1 : -1) * (bead_radius + 1e-7));
        auto p = bead_at<sim_t>(mm_point<D>(at));
        p.velocity[0] = units::velocity::from_value(k == 0 ? -speed : speed);
        sim.add_sphere(p);
    }
    const double dt = sim.time_step().value();
    auto overlap = [&](int k) {
        return bead_radius - std::abs(sim.position(static_cast<std::size_t>(k))[0].value() - wall_x[k]);
    };
    std::array<double, 2> previous{overlap(0), overlap(1)}, t_in{-1, -1}, t_out{-1, -1};
    while ((t_out[0] < 0 || t_out[1] < 0) && sim.time().value() < 5e-3) {
        sim.step();
        for (int k = 0; k < 2; ++k) {
            const auto i = static_cast<std::size_t>(k);
            const double now = overlap(k);
            const double crossing = sim.time().value() - dt * now / (now - previous[i]);
            if (previous[i] <= 0 && now > 0) t_in[i] = crossing;
            if (t_in[i] >= 0 && t_out[i] < 0 && previous[i] > 0 && now <= 0) t_out[i] = crossing;
            previous[i] = now;
        }
    }
    REQUIRE(t_out[0] > 0);
    REQUIRE(t_out[1] > 0);
    sim.step();
    std::array<std::array<double, 2>, 2> out{};
    for (std::size_t k = 0; k < 2; ++k) {
        out[k][0] = std::abs(sim.velocity(k)[0].value()) / speed;
        out[k][1] = t_out[k] - t_in[k];
        // The rebound is straight back: nothing tangential, no spin.
        for (std::size_t d = 1; d < D; ++d) CHECK(sim.velocity(k)[d].value() == 0.0);
    }
    return out;
}
} // namespace

TEST_CASE_TEMPLATE("two walls with different restitution: each rebound matches its wall's e within 1e-3", T,
                   config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    const auto r = two_wall_impacts<D>({material::rigid(), material::rigid()}, {0.9, 0.4}, 0.2);
    MESSAGE(D, "D per-wall restitution: e = 0.9 wall gives ", r[0][0], ", e = 0.4 wall gives ", r[1][0]);
    CHECK(r[0][0] == within(0.9, 1e-3));
    CHECK(r[1][0] == within(0.4, 1e-3));
}

TEST_CASE_TEMPLATE("two walls of different materials: each contact lasts the Hertz time of its own E* within 0.2 %",
                   T, config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    const material rubber{2.0_MPa, 0.45, 0.0_kg_per_m3};
    const double speed = 0.2;
    const auto r = two_wall_impacts<D>({material::rigid(), rubber}, {1.0, 1.0}, speed);
    double expected[2];
    const material walls[2] = {material::rigid(), rubber};
    for (int k = 0; k < 2; ++k) {
        expected[k] = hertz_elastic_impact(units::pressure::from_value(effective_youngs_modulus(beads, walls[k])),
                                           units::length::from_value(bead_radius),
                                           units::mass::from_value(bead_mass()), units::velocity::from_value(speed))
                          .duration.value();
    }
    MESSAGE(D, "D per-wall material: rigid wall t_c ", r[0][1] * 1e6, " us (Hertz ", expected[0] * 1e6,
            "), rubber wall t_c ", r[1][1] * 1e6, " us (Hertz ", expected[1] * 1e6, ")");
    CHECK(r[0][1] == within(expected[0], 2e-3));
    CHECK(r[1][1] == within(expected[1], 2e-3));
    CHECK(r[0][0] == within(1.0, 1e-4));
    CHECK(r[1][0] == within(1.0, 1e-4));
}

TEST_CASE_TEMPLATE("a frictionless wall makes no tangential force: a sliding sphere keeps its speed and gains no spin, "
                   "exactly",
                   T, config<float, 2>, config<double, 2>, config<float, 3>, config<double, 3>) {
    using Real = typename T::real;
    constexpr int D = T::dim;
    using sim_t =
        simulation<dim<D>, Real, hertz_mindlin, brute_force, velocity_verlet, boundary_set<plane>, gravity>;
    for (double mu : {0.0, 0.3}) {
        CAPTURE(mu);
        auto s = bead_settings<sim_t>(5.0_us);
        s.particle_particle = {0.5, 0.4}; // particle-particle friction does not reach the wall
        sim_t sim(s, gravity{});
        sim.add_wall(plane<Real, D>::through(mm_point<D>({}), axis_direction<D>(D - 1)), material::rigid(), {0.5, mu});
        std::array<double, D> x{};
        x[D - 1] = 1e3 * (bead_radius - static_overlap(effective_youngs_modulus(beads, material::rigid()), bead_radius));
        auto p = bead_at<sim_t>(mm_point<D>(x));
        p.velocity[0] = 0.2_m_per_s;
        sim.add_sphere(p);
        const Real u0 = sim.particles().template get<field::velocity>()[0][0];
        sim.run_for(20.0_ms);
        const Real u = sim.particles().template get<field::velocity>()[0][0];
        const auto w = sim.particles().template get<field::angular_velocity>()[0];
        if (mu == 0.0) {
            CHECK(u == u0);
            CHECK(squared_norm(w) == 0);
            if constexpr (D == 3) CHECK(sim.particles().template get<field::velocity>()[0][1] == 0);
        } else {
            // The contrast: with friction the sphere slows and spins up.
            CHECK(u < Real(0.99) * u0);
            CHECK(squared_norm(w) > 0);
        }
    }
}

namespace {
// A sphere sliding along a floor under gravity, in contact from the first step (it starts at the
// static overlap); returns the simulation after 20 ms.
template <int D>
hertz_scene<D, plane> slide_on_floor(double wall_friction) {
    using sim_t = hertz_scene<D, plane>;
    sim_t sim(bead_settings<sim_t>(2.0_us), gravity{});
    sim.add_wall(plane<double, D>::through(mm_point<D>({}), axis_direction<D>(D - 1)), material::rigid(),
                 {0.5, wall_friction});
    std::array<double, D> x{};
    x[D - 1] = 1e3 * (bead_radius - static_overlap(effective_youngs_modulus(beads, material::rigid()), bead_radius));
    auto p = bead_at<sim_t>(mm_point<D>(x));
    p.velocity[0] = units::velocity::from_value(0.1);
    sim.add_sphere(p);
    sim.run_for(20.0_ms);
    return sim;
}
} // namespace

TEST_CASE_TEMPLATE("a sphere sliding on a frictionless floor keeps its sliding speed to the bit and never spins; "
                   "with friction it slows and spins up",
                   T, config<double, 2>, config<double, 3>) {
    constexpr int D = T::dim;
    // mu = 0: the wall contact skips the tangential spring (coulomb_spring's unloaded case), so no
    // force along the floor, no torque, and the spring stays zero at every step.
    const auto frictionless = slide_on_floor<D>(0.0);
    CHECK(frictionless.velocity(0)[0].value() == 0.1);
    const auto w = frictionless.run_state().particles.template get<field::angular_velocity>()[0];
    CHECK(squared_norm(w) == 0.0);
    for (const auto& h : frictionless.run_state().wall_history) CHECK(h == vec<double, D>::Zero());
    CHECK(frictionless.run_state().step == 10000);
    // mu = 0.4: the same sphere on the same floor slides at a decelerating mu g (2/7 of 0.1 m/s is
    // lost within 2 u0 / (7 mu g) = 7.3 ms, then it rolls at 5/7 u0).
    const auto rough = slide_on_floor<D>(0.4);
    CHECK(rough.velocity(0)[0].value() == doctest::Approx(0.1 * 5.0 / 7.0).epsilon(0.01));
    const auto wr = rough.run_state().particles.template get<field::angular_velocity>()[0];
    CHECK(squared_norm(wr) > 0.0);
}
