// Memory per particle, in bytes: a frictional 3D scene (Hertz-Mindlin: rotation, tangential
// history) against a frictionless 2D scene (Hertz: neither), both with a Verlet list over cells
// and velocity Verlet, on the dense lattice of bench_common.hpp. The total is measured: this
// program replaces operator new and delete and counts the live heap bytes the simulation holds
// after its first steps; the parts are read off the containers (capacity, not size). With
// $TALUS_BENCH_BEDS set it also measures the silo scenes on their settled beds.
#include <cstdio>
#include <cstdlib>
#include <new>

#include "bench_common.hpp"

namespace {
std::size_t live_bytes = 0;
constexpr std::size_t header = 64; // keeps every alignment up to 64 and holds the size

void* counted_new(std::size_t n, std::size_t align) {
    const std::size_t h = std::max(header, align);
    void* raw = std::aligned_alloc(h, ((n + h + h - 1) / h) * h);
    if (!raw) throw std::bad_alloc();
    auto* base = static_cast<char*>(raw);
    reinterpret_cast<std::size_t*>(base + h)[-1] = n;
    reinterpret_cast<std::size_t*>(base + h)[-2] = h;
    live_bytes += n;
    return base + h;
}
void counted_delete(void* p) noexcept {
    if (!p) return;
    auto* q = static_cast<char*>(p);
    const std::size_t n = reinterpret_cast<std::size_t*>(q)[-1], h = reinterpret_cast<std::size_t*>(q)[-2];
    live_bytes -= n;
    std::free(q - h);
}
} // namespace

void* operator new(std::size_t n) { return counted_new(n, alignof(std::max_align_t)); }
void* operator new[](std::size_t n) { return counted_new(n, alignof(std::max_align_t)); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_new(n, static_cast<std::size_t>(a)); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_new(n, static_cast<std::size_t>(a)); }
void operator delete(void* p) noexcept { counted_delete(p); }
void operator delete[](void* p) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { counted_delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { counted_delete(p); }

namespace {

template <class Sim>
void report(const char* name, const Sim& sim, std::size_t before, bool reserve);

template <int D, class Real, class Law>
void measure(const char* name, std::size_t n, bool reserve) {
    using sim_type = talus::simulation<talus::dim<D>, Real, Law, talus::verlet_list<talus::cell_list>, talus::velocity_verlet,
                                       talus::boundary_set<talus::plane>>;
    const auto grains = bench::lattice<D>(n);
    const std::size_t before = live_bytes;
    sim_type sim(bench::standard_settings<sim_type>());
    bench::box_walls(sim, grains, {0.83, 0.15});
    if (reserve) sim.particles().reserve(n);
    bench::add_grains(sim, grains);
    sim.run_steps(3);
    report(name, sim, before, reserve);
}

/// The silo of the study on its settled bed (5 walls in 3D, 3 in 2D), outlet shut.
template <int D, class Real, class Law>
void measure_silo(const char* name, const bench::bed& b) {
    const std::size_t before = live_bytes;
    bench::precision_silo<D, Real, Law> s(b);
    for (int k = 0; k < 3; ++k) s.step();
    report(name, s.simulation(), before, true); // precision_silo reserves the particle store
}

template <class Sim>
void report(const char* name, const Sim& sim, std::size_t before, bool reserve) {
    using sim_type = Sim;
    {
        const double N = static_cast<double>(sim.particle_count());
        const double total = static_cast<double>(live_bytes - before) / N;
        const double fields = static_cast<double>(sim_type::store_type::bytes_per_particle());
        const auto& pairs = sim.pairs();
        const double list = static_cast<double>((pairs.neighbors.capacity() + pairs.offsets.capacity()) * sizeof(std::uint32_t)) / N;
        double pair_history = 0, wall_history = 0;
        const auto& st = sim.run_state();
        // The wall contacts: a candidate list (one row per particle, one entry per wall within the
        // skin) and, with history, one entry per candidate.
        wall_history = static_cast<double>((st.wall_contacts.neighbors.capacity() + st.wall_contacts.offsets.capacity()) *
                                           sizeof(std::uint32_t)) / N;
        if constexpr (sim_type::has_history) {
            pair_history = static_cast<double>(st.pair_history.capacity() * sizeof(typename sim_type::history_type)) / N;
            wall_history += static_cast<double>(st.wall_history.capacity() * sizeof(typename sim_type::history_type)) / N;
        }
        std::printf("%-34s %7zu %7s %7.1f %9.1f %9.1f %9.1f %7.1f %7.1f %7.2f %5zu\n", name, sim.particle_count(),
                    reserve ? "yes" : "no", fields, list, pair_history, wall_history,
                    total - fields - list - pair_history - wall_history, total, static_cast<double>(pairs.size()) / N,
                    sim.walls().size());
    }
}

} // namespace

int main() {
    std::printf("Bytes per particle (measured heap; N spheres of the dense lattice, 3 steps)\n");
    std::printf("%-34s %7s %7s %7s %9s %9s %9s %7s %7s %7s %5s\n", "scene", "N", "reserve", "fields", "pair list",
                "pair hist", "wall cont", "rest", "total", "pairs/N", "walls");
    for (bool reserve : {false, true}) {
        measure<3, double, talus::hertz_mindlin>("3D double Hertz-Mindlin (friction)", 100000, reserve);
        measure<2, double, talus::hertz>("2D double Hertz (frictionless)", 100000, reserve);
        measure<3, float, talus::hertz_mindlin>("3D float Hertz-Mindlin (friction)", 100000, reserve);
        measure<2, float, talus::hertz>("2D float Hertz (frictionless)", 100000, reserve);
    }
    // The silo beds, when bench_step or compare.sh has left them in $TALUS_BENCH_BEDS.
    if (const char* dir = std::getenv("TALUS_BENCH_BEDS")) {
        bench::bed b2, b3;
        if (bench::read_bed(std::string(dir) + "/bed3d.txt", b3)) {
            measure_silo<3, double, talus::hertz_mindlin>("silo 3D double Hertz-Mindlin", b3);
            measure_silo<3, double, talus::hertz>("silo 3D double Hertz", b3);
        }
        if (bench::read_bed(std::string(dir) + "/bed2d.txt", b2)) {
            measure_silo<2, double, talus::hertz_mindlin>("silo 2D double Hertz-Mindlin", b2);
            measure_silo<2, double, talus::hertz>("silo 2D double Hertz (frictionless)", b2);
        }
    }
    std::printf("fields: particle_store::bytes_per_particle(); pair list: offsets + neighbours of the list in use;\n"
                "pair hist: one tangential spring per listed pair; wall cont: the wall candidates and their springs;\n"
                "rest: the search's own arrays (Verlet reference positions, cells), the spare pair list kept\n"
                "for the next rebuild, and vector capacity beyond size. reserve: particles().reserve(N) first.\n");
    return 0;
}
