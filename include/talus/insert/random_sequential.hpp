#pragma once
// Random sequential insertion: spheres with radii uniform in [r_min, r_max] are placed at
// uniformly random points of a box, each rejected if it would overlap a particle already there
// or an excluded region (an obstacle). Deterministic for a given seed on every platform: the
// generator is mt19937_64, whose sequence the standard fixes, and the conversion to reals is ours.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "talus/core/error.hpp"
#include "talus/core/fields.hpp"
#include "talus/core/units.hpp"

namespace talus {

/// Uniform double in [0, 1) from 53 random bits.
inline double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

template <int Dim>
struct insertion_box {
    units::length_vector<Dim> lo;
    units::length_vector<Dim> hi;
};

template <int Dim>
struct insertion_result {
    std::size_t inserted = 0;
    std::size_t attempts = 0;
};

/// Inserts up to `count` spheres into `sim` (any talus::simulation of dimension Dim). `excluded(x, r)`
/// (SI doubles) returns true where a sphere may not go. Stops after `max_attempts` tries in all.
/// Ends with the simulation's placement check (Sim::check_placement) on the spheres it added.
template <class Sim, class Excluded>
insertion_result<Sim::dimension> insert_random_sequential(Sim& sim, const insertion_box<Sim::dimension>& box,
                                                          units::length r_min, units::length r_max, std::size_t count,
                                                          std::mt19937_64& rng, Excluded&& excluded,
                                                          std::size_t max_attempts) {
    constexpr int D = Sim::dimension;
    const double a = r_min.value(), b = r_max.value();
    require(a > 0, "insertion.r_min", a, "m", "> 0 m");
    require(b >= a, "insertion.r_max", b, "m", ">= r_min = " + detail::to_text(a) + " m");
    std::array<double, D> lo, hi;
    std::array<long, D> cells;
    const double h = 2 * b;
    long total_cells = 1;
    for (std::size_t d = 0; d < D; ++d) {
        lo[d] = box.lo[d].value();
        hi[d] = box.hi[d].value();
        require(hi[d] - lo[d] > 2 * b, "insertion.box", hi[d] - lo[d], "m",
                "wider than the largest diameter " + detail::to_text(2 * b) + " m in every direction");
        cells[d] = std::max(1L, static_cast<long>((hi[d] - lo[d]) / h));
        total_cells *= cells[d];
    }
    // Grid of the particles near the box: existing ones and those placed here.
    std::vector<std::vector<std::array<double, D + 1>>> grid(static_cast<std::size_t>(total_cells));
    auto cell_of = [&](const std::array<double, D + 1>& p, std::array<long, D>& c) {
        for (std::size_t d = 0; d < D; ++d) {
            c[d] = std::clamp(static_cast<long>((p[d] - lo[d]) / (hi[d] - lo[d]) * static_cast<double>(cells[d])), 0L,
                              cells[d] - 1);
        }
    };
    auto flat = [&](const std::array<long, D>& c) {
        long f = 0;
        for (int d = D - 1; d >= 0; --d) f = f * cells[static_cast<std::size_t>(d)] + c[static_cast<std::size_t>(d)];
        return static_cast<std::size_t>(f);
    };
    auto insert_in_grid = [&](const std::array<double, D + 1>& p) {
        std::array<long, D> c;
        cell_of(p, c);
        grid[flat(c)].push_back(p);
    };
    {
        const auto& x = sim.particles().template get<field::position>();
        const auto& r = sim.particles().template get<field::radius>();
        for (std::size_t i = 0; i < x.size(); ++i) {
            std::array<double, D + 1> p;
            bool near = true;
            for (std::size_t d = 0; d < D; ++d) {
                p[d] = static_cast<double>(x[i][static_cast<int>(d)]);
                near = near && p[d] > lo[d] - 2 * b && p[d] < hi[d] + 2 * b;
            }
            p[D] = static_cast<double>(r[i]);
            if (near) insert_in_grid(p);
        }
    }
    auto overlaps = [&](const std::array<double, D + 1>& p) {
        std::array<long, D> c, k, from, to;
        cell_of(p, c);
        for (std::size_t d = 0; d < D; ++d) {
            // Cells are at least one largest diameter wide, so touching spheres are in adjacent cells.
            from[d] = std::max(0L, c[d] - 1);
            to[d] = std::min(cells[d] - 1, c[d] + 1);
        }
        k = from;
        for (;;) {
            for (const auto& q : grid[flat(k)]) {
                double d2 = 0;
                for (std::size_t d = 0; d < D; ++d) d2 += (p[d] - q[d]) * (p[d] - q[d]);
                const double s = p[D] + q[D];
                if (d2 < s * s) return true;
            }
            std::size_t d = 0;
            for (; d < D; ++d) {
                if (++k[d] <= to[d]) break;
                k[d] = from[d];
            }
            if (d == D) return false;
        }
    };
    insertion_result<D> result;
    while (result.inserted < count && result.attempts < max_attempts) {
        ++result.attempts;
        std::array<double, D + 1> p;
        p[D] = a + (b - a) * uniform01(rng);
        for (std::size_t d = 0; d < D; ++d) p[d] = lo[d] + p[D] + (hi[d] - lo[d] - 2 * p[D]) * uniform01(rng);
        std::array<double, D> centre;
        for (std::size_t d = 0; d < D; ++d) centre[d] = p[d];
        if (excluded(centre, p[D]) || overlaps(p)) continue;
        insert_in_grid(p);
        typename Sim::sphere s{};
        for (std::size_t d = 0; d < D; ++d) s.position[d] = units::length::from_value(p[d]);
        s.radius = units::length::from_value(p[D]);
        sim.add_sphere(s);
        ++result.inserted;
    }
    // The spheres were kept apart here; the simulation's placement check (the one every step
    // runs first) also sees the walls, and names a sphere placed into one now rather than later.
    sim.check_placement();
    return result;
}

} // namespace talus
