// Integrator step: pre_force + post_force of each integrator over a store of N particles, with
// and without rotational state, 2D and 3D, float and double. Memory-bound loops: the numbers say
// what the integrator costs next to the force evaluation (bench_step).
#include <benchmark/benchmark.h>

#include <random>

#include "bench_common.hpp"

namespace {

template <class Integrator, class Real, int D, bool Rotating>
void integrator_step(benchmark::State& state) {
    using before = typename Integrator::template pre_force_access<Rotating>;
    using after = typename Integrator::template post_force_access<Rotating>;
    talus::particle_store<Real, D, talus::fields_of<before, after>> s;
    const auto n = static_cast<std::size_t>(state.range(0));
    std::mt19937_64 rng(5);
    for (std::size_t i = 0; i < n; ++i) {
        s.push_back_zero();
        s.template get<talus::field::mass>()[i] = static_cast<Real>(1.7e-6);
        for (int d = 0; d < D; ++d) {
            s.template get<talus::field::position>()[i][d] = static_cast<Real>(talus::uniform01(rng) * 0.1);
            s.template get<talus::field::velocity>()[i][d] = static_cast<Real>(talus::uniform01(rng) - 0.5);
            s.template get<talus::field::force>()[i][d] = static_cast<Real>(1e-5 * (talus::uniform01(rng) - 0.5));
        }
        if constexpr (Rotating) s.template get<talus::field::inertia>()[i] = static_cast<Real>(2e-13);
    }
    const Real dt = static_cast<Real>(1.5e-5);
    for (auto _ : state) {
        Integrator::pre_force(talus::view_of<before>(s), dt, talus::execution{});
        Integrator::post_force(talus::view_of<after>(s), dt, talus::execution{});
        benchmark::ClobberMemory();
    }
    state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(n));
    state.SetLabel("items = particle-steps");
}

} // namespace

#define TALUS_INTEGRATOR_BENCH(integ, rot)                                                                             \
    BENCHMARK_TEMPLATE(integrator_step, talus::integ, float, 2, rot)->Arg(100000);                                    \
    BENCHMARK_TEMPLATE(integrator_step, talus::integ, double, 2, rot)->Arg(100000);                                   \
    BENCHMARK_TEMPLATE(integrator_step, talus::integ, float, 3, rot)->Arg(100000);                                    \
    BENCHMARK_TEMPLATE(integrator_step, talus::integ, double, 3, rot)->Arg(100000)

TALUS_INTEGRATOR_BENCH(velocity_verlet, false);
TALUS_INTEGRATOR_BENCH(velocity_verlet, true);
TALUS_INTEGRATOR_BENCH(symplectic_euler, false);
TALUS_INTEGRATOR_BENCH(symplectic_euler, true);

BENCHMARK_MAIN();
