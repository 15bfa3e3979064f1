// failtest-expect: static assertion failed: the contact law applies torque but the integrator has no rotational state
// failtest-expect: In instantiation of .class talus::pipeline<talus::dim<3>, double, talus::contact_model<talus::hertz_normal, talus::mindlin_tangential>, talus::brute_force, translation_only_euler,
// failtest-max-errors: 1
// A frictional law (Hertz-Mindlin makes torque) with an integrator that cannot turn particles.
// The frictionless Hertz law with the same integrator is a valid scene.
#include "talus/talus.hpp"

using namespace talus;
using namespace talus::literals;

/// Symplectic Euler for the translation only: the store it asks for has no spin, torque or inertia.
struct translation_only_euler {
    static constexpr bool supports_rotation = false;

    template <bool Rotating>
    using pre_force_access = field_access<reads<field::velocity>, writes<field::position>>;
    template <bool Rotating>
    using post_force_access = field_access<reads<field::force, field::mass>, writes<field::velocity>>;

    template <class View>
    static void pre_force(const View& s, typename View::real_type dt, const execution&) {
        const auto x = s.template get<field::position>();
        const auto v = s.template get<field::velocity>();
        for (std::size_t i = 0; i < s.size(); ++i) x[i] += dt * v[i];
    }

    template <class View>
    static void post_force(const View& s, typename View::real_type dt, const execution&) {
        const auto v = s.template get<field::velocity>();
        const auto f = s.template get<field::force>();
        const auto m = s.template get<field::mass>();
        for (std::size_t i = 0; i < s.size(); ++i) v[i] += (dt / m[i]) * f[i];
    }
};

#ifdef TALUS_FAILTEST
using law = hertz_mindlin;
#else
using law = hertz;
#endif
using scene = simulation<dim<3>, double, law, brute_force, translation_only_euler, no_boundaries>;

int main() {
    scene::settings settings;
    settings.particle_material = {5.0_MPa, 0.22, 2500.0_kg_per_m3};
    settings.particle_particle = {0.9, 0.3};
    settings.time_step = 1.0_us;
    scene sim(settings);
    sim.add_sphere({{0.0_m, 0.0_m, 0.0_m}, 1.0_mm, {1.0_m_per_s, 0.0_m_per_s, 0.0_m_per_s}});
    sim.add_sphere({{2.5_mm, 0.0_m, 0.0_m}, 1.0_mm});
    sim.run_steps(10);
    return sim.particle_count() == 2 ? 0 : 1;
}
