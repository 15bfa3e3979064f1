#pragma once
// The silo run that the thread-count identity test compares: 3D, Hertz-Mindlin with contact
// history, recycling on; filled, settled, then discharged for `discharge_steps` steps, which
// include neighbour rebuilds, removals and recycling. The digest is every byte of the final state:
// each particle field, the pair list and its history, the wall contacts and theirs, the clock.
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "silo.hpp"

namespace silo_digest {

using namespace talus::literals;

struct outcome {
    std::string digest;
    std::uint64_t steps = 0;
    std::uint64_t builds = 0;
    std::size_t removed = 0;
    std::size_t recycled = 0;
    std::size_t particles = 0;
    std::size_t pairs = 0;
    std::uint64_t sorts = 0;
};

inline silo::config identity_silo(int threads) {
    silo::config c;
    c.dim = 3;
    c.width = 24.0_mm;
    c.outlet = 7.0_mm;
    c.fill_height = 16.0_mm;
    c.settle_max = 0.03_s;
    c.duration = 0.2_s;
    c.steady_from = 0.05_s;
    c.profile_times = {0.1_s};
    c.profile_window = 0.04_s;
    c.recycle = true;
    c.threads = threads;
    return c;
}

class fnv1a {
public:
    template <class T>
    void add(const T* data, std::size_t count) {
        const auto* bytes = reinterpret_cast<const unsigned char*>(data);
        for (std::size_t k = 0; k < count * sizeof(T); ++k) {
            h_ ^= bytes[k];
            h_ *= 0x100000001b3ull;
        }
    }
    template <class Range>
    void add_range(const Range& r) {
        add(r.data(), r.size());
    }
    std::string hex() const {
        std::ostringstream s;
        s << std::hex << h_;
        return s.str();
    }

private:
    std::uint64_t h_ = 0xcbf29ce484222325ull;
};

/// `min_parallel_items`: loops shorter than this run on one thread; the test lowers it so that
/// every stage of this small scene takes the threaded path.
inline outcome run(int threads, std::size_t min_parallel_items, std::uint64_t discharge_steps) {
    silo::scene<3> scene(identity_silo(threads));
    scene.simulation().stages().set_min_parallel_items(min_parallel_items);
    silo::result r;
    scene.fill(r);
    scene.settle(r);
    scene.open_outlet();
    for (std::uint64_t k = 0; k < discharge_steps; ++k) scene.discharge_step(r);
    const auto& sim = scene.simulation();
    const auto& st = sim.run_state();
    fnv1a h;
    [&]<class... Fs>(talus::type_list<Fs...>) {
        (h.add_range(st.particles.template get<Fs>()), ...);
    }(typename silo::scene<3>::sim_type::fields{});
    h.add_range(st.pairs.offsets);
    h.add_range(st.pairs.neighbors);
    h.add_range(st.pair_history);
    h.add_range(st.wall_contacts.offsets);
    h.add_range(st.wall_contacts.neighbors);
    h.add_range(st.wall_history);
    h.add(&st.step, 1);
    h.add(&st.time, 1);
    h.add(&st.next_id, 1);
    outcome o;
    o.digest = h.hex();
    o.steps = st.step;
    o.builds = sim.neighbor_statistics().builds;
    o.removed = r.discharge.events();
    o.recycled = r.recycled;
    o.particles = sim.particle_count();
    o.pairs = st.pairs.size();
    o.sorts = sim.stages().sorts();
    return o;
}

} // namespace silo_digest
