#pragma once
// Linked cells: particles are binned into cells no smaller than half the largest contact distance,
// and only the 5^Dim surrounding cells are searched. Rebuilt every step when used alone; wrapped by
// verlet_list to be rebuilt only when particles have moved far enough.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "talus/core/error.hpp"
#include "talus/core/execution.hpp"
#include "talus/core/vec.hpp"
#include "talus/core/pair_list.hpp"
#include "talus/core/space.hpp"
#include "talus/neighbor/skinless_search.hpp"

namespace talus {

struct cell_list {
    template <class Real, int Dim>
    class engine : public skinless_search<engine<Real, Dim>, Real, Dim> {
    public:
        engine() = default;
        explicit engine(const cell_list&) {}

        /// All pairs with |x_i - x_j| < r_i + r_j + skin, rows sorted. The binning is serial (one
        /// pass); the rows are found in parallel, each by one thread (fill_rows). In a periodic
        /// `space` the cells tile the box along its periodic axes, the cells at both ends are
        /// neighbours, and distances are to the nearest image.
        template <class Space = open_box<Real, Dim>>
        void build_with_skin(std::span<const vec<Real, Dim>> x, std::span<const Real> r, Real skin, pair_list& out,
                             const execution& ex = execution{}, const Space& space = {}) {
            const std::size_t n = x.size();
            out.clear(n);
            if (n == 0) return;
            bin(x, r, skin, space);
            fill_rows(ex, n, out, row_buffers_, [&](std::size_t i, std::vector<std::uint32_t>& row) {
                const auto ci = cell_coords(x[i]);
                const std::size_t row_begin = row.size();
                const vec<Real, Dim> xi = x[i];
                const Real reach = r[i] + skin;
                visit_neighbour_ranges<Space>(ci, [&](std::uint32_t first, std::uint32_t last) {
                    for (std::uint32_t k = first; k < last; ++k) {
                        const std::uint32_t j = sorted_[k];
                        if (j <= i) continue;
                        const Real cut = reach + binned_[k].r;
                        if (space.displacement(xi, binned_[k].x).squaredNorm() < cut * cut) row.push_back(j);
                    }
                });
                std::sort(row.begin() + static_cast<std::ptrdiff_t>(row_begin), row.end());
            });
        }

        std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }

    private:
        template <class Space>
        void bin(std::span<const vec<Real, Dim>> x, std::span<const Real> r, Real skin, const Space& space) {
            const std::size_t n = x.size();
            std::array<double, Dim> lo, hi;
            lo.fill(std::numeric_limits<double>::infinity());
            hi.fill(-std::numeric_limits<double>::infinity());
            double rmax = 0;
            for (std::size_t i = 0; i < n; ++i) {
                for (int d = 0; d < Dim; ++d) {
                    const double v = static_cast<double>(x[i][d]);
                    if (!std::isfinite(v)) {
                        throw simulation_error("neighbour search: particle " + std::to_string(i) +
                                               " has a non-finite position component " + std::to_string(d));
                    }
                    lo[d] = std::min(lo[d], v);
                    hi[d] = std::max(hi[d], v);
                }
                rmax = std::max(rmax, static_cast<double>(r[i]));
            }
            if constexpr (Space::periodic) {
                for (int d = 0; d < Dim; ++d) {
                    if (Space::wraps(d)) {
                        lo[d] = static_cast<double>(space.lower[d]);
                        hi[d] = static_cast<double>(space.upper[d]);
                    }
                }
            } else {
                (void)space;
            }
            double h = std::max((2.0 * rmax + static_cast<double>(skin)) / split, 1e-300);
            // Cap the grid at a few cells per particle: a particle far away must not make the grid huge.
            const double max_cells = std::max(64.0, 4.0 * static_cast<double>(n));
            for (;;) {
                double total = 1;
                for (int d = 0; d < Dim; ++d) {
                    counts_[d] = static_cast<std::int64_t>(std::max(1.0, std::floor((hi[d] - lo[d]) / h)));
                    total *= static_cast<double>(counts_[d]);
                }
                if (total <= max_cells) break;
                h *= std::pow(total / max_cells, 1.0 / Dim) * 1.0001;
            }
            for (int d = 0; d < Dim; ++d) {
                origin_[d] = lo[d];
                inverse_width_[d] = static_cast<double>(counts_[d]) / std::max(hi[d] - lo[d], 1e-300);
            }
            std::size_t cells = 1;
            for (int d = 0; d < Dim; ++d) cells *= static_cast<std::size_t>(counts_[d]);
            cell_start_.assign(cells + 1, 0);
            cell_of_.resize(n);
            for (std::size_t i = 0; i < n; ++i) {
                cell_of_[i] = flat(cell_coords(x[i]));
                ++cell_start_[cell_of_[i] + 1];
            }
            for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
            sorted_.resize(n);
            fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
            for (std::size_t i = 0; i < n; ++i) sorted_[fill_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
            binned_.resize(n);
            for (std::size_t k = 0; k < n; ++k) binned_[k] = {x[sorted_[k]], r[sorted_[k]]};
        }

        std::array<std::int64_t, Dim> cell_coords(const vec<Real, Dim>& p) const {
            std::array<std::int64_t, Dim> c;
            for (int d = 0; d < Dim; ++d) {
                const auto k = static_cast<std::int64_t>((static_cast<double>(p[d]) - origin_[d]) * inverse_width_[d]);
                c[d] = std::clamp<std::int64_t>(k, 0, counts_[d] - 1);
            }
            return c;
        }

        std::size_t flat(const std::array<std::int64_t, Dim>& c) const {
            std::size_t f = 0;
            for (int d = Dim - 1; d >= 0; --d) f = f * static_cast<std::size_t>(counts_[d]) + static_cast<std::size_t>(c[d]);
            return f;
        }

        /// The cells within `split` cells of c along every axis, as ranges [first, last) of
        /// sorted_. Along axis 0, the fastest in flat(), the cells of an open axis are adjacent,
        /// so each row of them is one range. Along a periodic axis the neighbours of the end cells
        /// are across the boundary; with fewer than 2 split + 1 cells on it every cell is visited once.
        template <class Space, class F>
        void visit_neighbour_ranges(const std::array<std::int64_t, Dim>& c, F&& f) const {
            std::array<std::int64_t, Dim> lo, hi;
            for (int d = 0; d < Dim; ++d) {
                if (Space::wraps(d)) {
                    const bool few = counts_[d] < 2 * split + 1;
                    lo[d] = few ? 0 : c[d] - split;
                    hi[d] = few ? counts_[d] - 1 : c[d] + split;
                } else {
                    lo[d] = std::max<std::int64_t>(c[d] - split, 0);
                    hi[d] = std::min<std::int64_t>(c[d] + split, counts_[d] - 1);
                }
            }
            constexpr int first_stepped = Space::wraps(0) ? 0 : 1;
            const auto row_length = static_cast<std::size_t>(Space::wraps(0) ? 1 : hi[0] - lo[0] + 1);
            std::array<std::int64_t, Dim> k = lo;
            for (;;) {
                std::size_t cell;
                if constexpr (Space::periodic) {
                    std::array<std::int64_t, Dim> wrapped = k;
                    for (int d = 0; d < Dim; ++d)
                        if (Space::wraps(d)) wrapped[d] = (k[d] + counts_[d]) % counts_[d];
                    cell = flat(wrapped);
                } else {
                    cell = flat(k);
                }
                f(cell_start_[cell], cell_start_[cell + row_length]);
                int d = first_stepped;
                while (d < Dim) {
                    if (++k[d] <= hi[d]) break;
                    k[d] = lo[d];
                    ++d;
                }
                if (d == Dim) break;
            }
        }

        /// Cells are 1/split of the largest contact distance wide: the (2 split + 1)^Dim cells
        /// searched then cover less volume around a particle than 3^Dim cells of the full width
        /// (5^3 / 8 = 15.6 against 27 full cells in 3D). The positions and radii are copied in
        /// cell order, so each range is read from contiguous memory.
        static constexpr int split = 2;
        struct binned_particle {
            vec<Real, Dim> x;
            Real r;
        };
        std::vector<binned_particle> binned_;
        std::array<std::int64_t, Dim> counts_{};
        std::array<double, Dim> origin_{};
        std::array<double, Dim> inverse_width_{};
        std::vector<std::uint32_t> cell_start_, fill_, sorted_;
        std::vector<std::size_t> cell_of_;
        std::vector<std::vector<std::uint32_t>> row_buffers_;
    };
};

} // namespace talus
