#pragma once
// Contact history in a flat table aligned with a pair list: entry k belongs to pair k. When the
// list is rebuilt (or particles are renumbered by removal) the table is remapped by merging the
// sorted rows of the old and new lists, so history survives rebuilds. The same remap serves the
// wall contacts, whose rows hold wall ids (not renumbered) instead of particle indices.
#include <cstdint>
#include <vector>

#include "talus/core/execution.hpp"
#include "talus/core/index_map.hpp"
#include "talus/core/pair_list.hpp"
#include "talus/core/vec.hpp"

namespace talus {

/// What the entries of a list's rows are: particles (renumbered with the rows) or walls (kept).
enum class row_entries { particles, walls };

/// Moves `values` (aligned with `before`) to the layout of `after`. `map` (old index -> new index,
/// or removed_index) renumbers the particles of `before`; empty means unchanged numbering. An
/// entry of `after` not in `before` starts at zero. Rows are remapped in parallel: each new row
/// is written by the one old row that maps to it.
template <class History>
void remap_history(std::vector<History>& values, const pair_list& before, const pair_list& after, const index_map& map,
                   row_entries entries, const execution& ex, std::vector<History>& next) {
    next.assign(after.size(), zero_value<History>());
    const bool renumbered = !map.empty();
    const bool renumber_columns = renumbered && entries == row_entries::particles;
    const std::size_t old_rows = values.size() == before.size() ? before.particle_count() : 0;
    parallel_for(ex, old_rows, [&](std::size_t i) {
        const std::uint32_t ni = renumbered ? map[i] : static_cast<std::uint32_t>(i);
        if (ni == removed_index || ni >= after.particle_count()) return;
        const auto old_row = before.row(i);
        const auto new_row = after.row(ni);
        std::size_t a = 0, b = 0;
        while (a < old_row.size() && b < new_row.size()) {
            const std::uint32_t j = renumber_columns ? map[old_row[a]] : old_row[a];
            if (j == removed_index) {
                ++a;
                continue;
            }
            if (j < new_row[b]) {
                ++a;
            } else if (new_row[b] < j) {
                ++b;
            } else {
                next[after.offsets[ni] + b] = values[before.offsets[i] + a];
                ++a;
                ++b;
            }
        }
    });
    values.swap(next);
}

} // namespace talus
