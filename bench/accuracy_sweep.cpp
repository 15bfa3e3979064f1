// The measuring half of the accuracy-vs-time study (docs/accuracy-vs-time.md; the driver is
// bench/accuracy_vs_time.py). One invocation measures one setting and prints one JSON object:
//
//   accuracy_sweep impact VARIANT DT_FRACTION
//       errors against exact answers for impacts of the silo's spheres (d = 1.1 mm glass beads,
//       E = 5 MPa): the restitution of a damped head-on impact (e = 0.97, 0.5 m/s), the contact
//       time and the peak overlap of the elastic head-on impact (Hertz; Johnson 1985, sec. 11.4),
//       and the rebound angle of an elastic oblique impact on a wall that slides throughout
//       (tan = v_t / v_n = 5 > 3.5 mu (1 + e) = 2.8, Chung & Ooi 2011 test 6 regime: the centre
//       leaves with v_t - 2 mu v_n, the normal speed reversed).
//
//   accuracy_sweep silo VARIANT DT_FRACTION SKIN_MM CHECK_EVERY REPLICA DISCHARGE_S STEADY_FROM_S
//       the flow rate Q of the silo of the benchmarks (width 100 mm, outlet 12.5 mm, 60 mm settled
//       fill) from the cached settled bed ($TALUS_BENCH_BEDS/bed<dim>d.txt), with the CPU and wall
//       time of the discharge. REPLICA > 0 shifts every sphere by up to 10 nm (seeded by REPLICA):
//       an independent realisation of the same flow, for the noise floor of Q.
//
// VARIANT is <dim>d-<precision>-<law>-<integrator>: 2d|3d, double|float, hm (Hertz-Mindlin) | lsd
// (linear spring-dashpot whose stiffness gives the Hertz contact time of the 0.5 m/s pair impact
// and whose damping gives the same e), vv (velocity Verlet) | se (symplectic Euler).
#include <chrono>
#include <cstdio>
#include <ctime>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_common.hpp"

namespace {

using namespace talus::literals;
namespace units = talus::units;

constexpr double impact_speed = 0.5; // m/s, of the head-on pair impacts: the outlet's speeds
constexpr double grain_radius = 0.55e-3;

double grain_mass() { return bench::glass().density.value() * 4.0 / 3.0 * std::numbers::pi * std::pow(grain_radius, 3); }

/// The Hertz contact of two mean grains closing at impact_speed: what the linear law is matched to.
talus::hertz_impact pair_hertz_impact() {
    return talus::hertz_elastic_impact(
        units::pressure::from_value(talus::effective_youngs_modulus(bench::glass(), bench::glass())),
        units::length::from_value(grain_radius / 2), units::mass::from_value(grain_mass() / 2),
        units::velocity::from_value(impact_speed));
}

template <class Law>
Law make_law(double restitution) {
    Law law{};
    if constexpr (std::is_same_v<Law, talus::linear_spring_dashpot>) {
        // k from t_c = pi / sqrt(k / m* (1 - beta^2)): the Hertz pair contact time at impact_speed.
        const double t_c = pair_hertz_impact().duration.value(), m = grain_mass() / 2;
        const double beta = talus::damping_ratio(restitution);
        law.normal.stiffness = units::stiffness::from_value(m * std::pow(std::numbers::pi / t_c, 2) / (1 - beta * beta));
    }
    return law;
}

template <int D, class Real, class Law, class Integrator, template <class, int> class... Walls>
using impact_simulation = talus::simulation<talus::dim<D>, Real, Law, talus::brute_force, Integrator, talus::boundary_set<Walls...>>;

template <class Sim>
typename Sim::settings impact_settings(double dt_fraction, talus::interaction contact) {
    auto s = bench::standard_settings<Sim>();
    s.particle_particle = contact;
    s.contact_law = make_law<typename Sim::law_type>(contact.restitution);
    const double t_r = talus::rayleigh_time(units::length::from_value(grain_radius), bench::glass().density, bench::glass()).value();
    s.time_step = units::time::from_value(dt_fraction * t_r);
    return s;
}

/// Where the gap g (< 0 in contact) crossed zero between two steps, by linear interpolation.
double crossing(double t0, double g0, double t1, double g1) { return t0 + (t1 - t0) * g0 / (g0 - g1); }

struct pair_impact {
    double restitution = 0, contact_time = 0, peak_overlap = 0;
};

/// Two grains closing head-on at impact_speed, no gravity.
template <int D, class Real, class Law, class Integrator>
pair_impact head_on(double dt_fraction, double restitution) {
    using sim_type = impact_simulation<D, Real, Law, Integrator>;
    sim_type sim(impact_settings<sim_type>(dt_fraction, {restitution, 0.4}));
    typename sim_type::sphere a, b;
    a.radius = b.radius = units::length::from_value(grain_radius);
    b.position[0] = units::length::from_value(2 * grain_radius + 1e-6);
    a.velocity[0] = units::velocity::from_value(impact_speed / 2);
    b.velocity[0] = units::velocity::from_value(-impact_speed / 2);
    sim.add_sphere(a);
    sim.add_sphere(b);
    auto gap = [&] { return sim.position(1)[0].value() - sim.position(0)[0].value() - 2 * grain_radius; };
    pair_impact out;
    double g = gap(), t = 0, start = -1;
    for (;;) {
        sim.step();
        const double g1 = gap(), t1 = sim.time().value();
        if (g > 0 && g1 <= 0) start = crossing(t, g, t1, g1);
        out.peak_overlap = std::max(out.peak_overlap, -g1);
        if (start >= 0 && g <= 0 && g1 > 0) {
            out.contact_time = crossing(t, g, t1, g1) - start;
            break;
        }
        g = g1;
        t = t1;
        if (t > 0.01) throw std::runtime_error("the head-on impact did not end within 10 ms");
    }
    out.restitution = (sim.velocity(1)[0].value() - sim.velocity(0)[0].value()) / impact_speed;
    return out;
}

/// An elastic grain hitting the floor at v_n = 0.1 m/s, v_t = 0.5 m/s: the rebound angle of its centre.
template <int D, class Real, class Law, class Integrator>
double oblique_rebound_angle(double dt_fraction, double friction) {
    using sim_type = impact_simulation<D, Real, Law, Integrator, talus::plane>;
    const talus::interaction elastic{1.0, friction};
    sim_type sim(impact_settings<sim_type>(dt_fraction, elastic));
    constexpr int up = D - 1;
    units::length_vector<D> origin{};
    std::array<double, D> normal{};
    normal[up] = 1;
    sim.add_wall(talus::plane<Real, D>::through(origin, normal), talus::material::rigid(), elastic);
    typename sim_type::sphere s;
    s.radius = units::length::from_value(grain_radius);
    s.position[up] = units::length::from_value(grain_radius + 1e-6);
    s.velocity[0] = units::velocity::from_value(0.5);
    s.velocity[up] = units::velocity::from_value(-0.1);
    sim.add_sphere(s);
    while (sim.position(0)[up].value() < grain_radius + 2e-6) {
        sim.step();
        if (sim.time().value() > 0.01) throw std::runtime_error("the oblique impact did not end within 10 ms");
    }
    return std::atan2(sim.velocity(0)[0].value(), sim.velocity(0)[up].value());
}

template <int D, class Real, class Law, class Integrator>
void measure_impact(double dt_fraction) {
    const double e = 0.97, mu = 0.4;
    const pair_impact damped = head_on<D, Real, Law, Integrator>(dt_fraction, e);
    const pair_impact elastic = head_on<D, Real, Law, Integrator>(dt_fraction, 1.0);
    const double angle = oblique_rebound_angle<D, Real, Law, Integrator>(dt_fraction, mu);
    const talus::hertz_impact hertz = pair_hertz_impact();
    const double exact_angle = std::atan2(0.5 - 2 * mu * 0.1, 0.1);
    std::printf("{\"kind\": \"impact\", \"dt_fraction\": %.6g, \"restitution\": %.9g, \"restitution_exact\": %.9g, "
                "\"contact_time\": %.9g, \"contact_time_exact\": %.9g, \"peak_overlap\": %.9g, \"peak_overlap_exact\": %.9g, "
                "\"rebound_angle\": %.9g, \"rebound_angle_exact\": %.9g}\n",
                dt_fraction, damped.restitution, e, elastic.contact_time, hertz.duration.value(), elastic.peak_overlap,
                hertz.max_overlap.value(), angle, exact_angle);
}

std::string json_number(double x) {
    if (!std::isfinite(x)) return "null";
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", x);
    return text;
}

double cpu_now() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

template <int D, class Real, class Law, class Integrator>
void measure_silo(double dt_fraction, double skin, std::uint32_t check_every, int replica, double discharge, double steady_from) {
    bench::bed b = bench::cached_bed(D);
    if (replica > 0) {
        std::mt19937_64 rng(static_cast<std::uint64_t>(replica));
        for (auto& g : b.grains)
            for (int k = 0; k < D; ++k) g.x[static_cast<std::size_t>(k)] += 1e-8 * (2 * talus::uniform01(rng) - 1);
    }
    silo::config c = bench::silo_config(D, b.fill_height);
    c.time_step_fraction = dt_fraction;
    c.skin = units::length::from_value(skin);
    bench::precision_silo<D, Real, Law, Integrator> s(b, c, make_law<Law>(c.particle_particle.restitution), check_every);
    auto& sim = s.simulation();
    auto mass_inside = [&] {
        // Views are taken afresh: removal changes the particle count, and a view is of one moment.
        const auto x = sim.particles().template get<talus::field::position>();
        const auto m = sim.particles().template get<talus::field::mass>();
        double total = 0;
        for (std::size_t i = 0; i < x.size(); ++i)
            if (x[i][D - 1] > 0) total += static_cast<double>(m[i]);
        return total;
    };
    const double dt = sim.time_step().value();
    const auto steps = static_cast<std::uint64_t>(std::llround(discharge / dt));
    const auto sample_every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(1e-3 / dt)));
    const std::size_t initial = sim.particle_count();
    // Least-squares slope of the mass inside against time over [steady_from, discharge].
    double n = 0, st = 0, sm = 0, stt = 0, stm = 0;
    double particle_steps = 0;
    s.open_outlet();
    const double cpu0 = cpu_now();
    const auto wall0 = std::chrono::steady_clock::now();
    for (std::uint64_t k = 1; k <= steps; ++k) {
        particle_steps += static_cast<double>(s.step());
        if (k % sample_every == 0) {
            const double t = static_cast<double>(k) * dt;
            if (t >= steady_from) {
                const double mass = mass_inside();
                n += 1;
                st += t;
                sm += mass;
                stt += t * t;
                stm += t * mass;
            }
        }
    }
    const double cpu = cpu_now() - cpu0;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    // Fewer than two samples in the window (a run shorter than the window): no rate, printed as null.
    const double flow = n >= 2 ? -(n * stm - st * sm) / (n * stt - st * st) : std::nan("");
    const talus::neighbor_search_statistics stats = sim.neighbor_statistics();
    std::printf("{\"kind\": \"silo\", \"dt_fraction\": %.6g, \"time_step\": %.9g, \"skin\": %.6g, \"check_every\": %u, "
                "\"replica\": %d, \"discharge\": %.6g, \"steady_from\": %.6g, \"flow_rate\": %s, \"particles\": %zu, "
                "\"discharged\": %zu, \"steps\": %llu, \"particle_steps\": %.9g, \"cpu_seconds\": %.6g, \"wall_seconds\": %.6g, "
                "\"builds\": %llu, \"dangerous_builds\": %llu, \"missed_contacts\": %llu}\n",
                dt_fraction, dt, skin, check_every, replica, discharge, steady_from, json_number(flow).c_str(), initial,
                initial - sim.particle_count(), static_cast<unsigned long long>(steps), particle_steps, cpu, wall,
                static_cast<unsigned long long>(stats.builds), static_cast<unsigned long long>(stats.dangerous_builds),
                static_cast<unsigned long long>(stats.missed_contacts));
}

struct arguments {
    std::vector<std::string> v;
    double number(std::size_t k, const char* name) const {
        if (k >= v.size()) throw std::invalid_argument(std::string("missing argument ") + name);
        std::size_t used = 0;
        const double x = std::stod(v[k], &used);
        if (used != v[k].size()) throw std::invalid_argument(std::string(name) + ": not a number: " + v[k]);
        return x;
    }
};

template <int D, class Real, class Law, class Integrator>
void run(const arguments& a) {
    const double dt_fraction = a.number(2, "DT_FRACTION");
    if (a.v[0] == "impact") return measure_impact<D, Real, Law, Integrator>(dt_fraction);
    const double check = a.number(4, "CHECK_EVERY");
    if (!(check >= 1) || check != std::floor(check)) throw std::invalid_argument("CHECK_EVERY: an integer >= 1");
    measure_silo<D, Real, Law, Integrator>(dt_fraction, a.number(3, "SKIN_MM") * 1e-3, static_cast<std::uint32_t>(check),
                                           static_cast<int>(a.number(5, "REPLICA")), a.number(6, "DISCHARGE_S"),
                                           a.number(7, "STEADY_FROM_S"));
}

/// The variants the study sweeps: each is one more instantiation of the whole simulation.
void dispatch(const arguments& a) {
    using talus::hertz_mindlin, talus::linear_spring_dashpot, talus::velocity_verlet, talus::symplectic_euler;
    const std::string& v = a.v[1];
    if (v == "2d-double-hm-vv") return run<2, double, hertz_mindlin, velocity_verlet>(a);
    if (v == "3d-double-hm-vv") return run<3, double, hertz_mindlin, velocity_verlet>(a);
    if (v == "2d-float-hm-vv") return run<2, float, hertz_mindlin, velocity_verlet>(a);
    if (v == "3d-float-hm-vv") return run<3, float, hertz_mindlin, velocity_verlet>(a);
    if (v == "2d-double-hm-se") return run<2, double, hertz_mindlin, symplectic_euler>(a);
    if (v == "3d-double-hm-se") return run<3, double, hertz_mindlin, symplectic_euler>(a);
    if (v == "2d-double-lsd-vv") return run<2, double, linear_spring_dashpot, velocity_verlet>(a);
    if (v == "3d-double-lsd-vv") return run<3, double, linear_spring_dashpot, velocity_verlet>(a);
    throw std::invalid_argument("VARIANT: unknown '" + v +
                                "'; one of 2d|3d-double-hm-vv, 2d|3d-float-hm-vv, 2d|3d-double-hm-se, 2d|3d-double-lsd-vv");
}

} // namespace

int main(int argc, char** argv) {
    arguments a{{argv + 1, argv + argc}};
    const bool impact = !a.v.empty() && a.v[0] == "impact", silo_run = !a.v.empty() && a.v[0] == "silo";
    if (!(impact && a.v.size() == 3) && !(silo_run && a.v.size() == 8)) {
        std::fprintf(stderr, "usage: %s impact VARIANT DT_FRACTION\n"
                             "       %s silo VARIANT DT_FRACTION SKIN_MM CHECK_EVERY REPLICA DISCHARGE_S STEADY_FROM_S\n",
                     argv[0], argv[0]);
        return 2;
    }
    try {
        dispatch(a);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "accuracy_sweep: %s\n", e.what());
        return 1;
    }
    return 0;
}
