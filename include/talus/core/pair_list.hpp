#pragma once
// Candidate pairs in compressed-row form: for each particle i, the sorted indices j > i of the
// particles that may touch it. Contact history is stored in the same order (pair_history.hpp).
// The same form lists each particle's candidate walls (sorted wall ids), with their history.
#include <algorithm>
#include <cstdint>
#include <span>
#include <vector>

#include "talus/core/execution.hpp"

namespace talus {

struct pair_list {
    std::vector<std::uint32_t> offsets{0}; ///< row i is neighbors[offsets[i], offsets[i+1])
    std::vector<std::uint32_t> neighbors;

    std::size_t particle_count() const { return offsets.size() - 1; }
    std::size_t size() const { return neighbors.size(); }
    std::span<const std::uint32_t> row(std::size_t i) const {
        return {neighbors.data() + offsets[i], neighbors.data() + offsets[i + 1]};
    }
    void clear(std::size_t particles) {
        offsets.assign(1, 0);
        offsets.reserve(particles + 1);
        neighbors.clear();
    }
};

/// Builds `out` with n rows, row i being what row(i, buffer) appends to buffer (sorted). Rows are
/// made in parallel, one contiguous block of rows per thread, and joined in row order: the list is
/// the same for any thread count. `scratch` keeps the per-block buffers between builds.
template <class RowFn>
void fill_rows(const execution& ex, std::size_t n, pair_list& out, std::vector<std::vector<std::uint32_t>>& scratch,
               RowFn&& row) {
    const std::size_t blocks = block_count(ex, n);
    out.offsets.assign(n + 1, 0);
    if (blocks == 1) {
        out.neighbors.clear();
        for (std::size_t i = 0; i < n; ++i) {
            row(i, out.neighbors);
            out.offsets[i + 1] = static_cast<std::uint32_t>(out.neighbors.size());
        }
        return;
    }
    scratch.resize(blocks);
    parallel_blocks(ex, n, blocks, [&](std::size_t begin, std::size_t end, std::size_t b) {
        std::vector<std::uint32_t>& buffer = scratch[b];
        buffer.clear();
        for (std::size_t i = begin; i < end; ++i) {
            row(i, buffer);
            out.offsets[i + 1] = static_cast<std::uint32_t>(buffer.size());
        }
    });
    std::vector<std::uint32_t> base(blocks + 1, 0);
    for (std::size_t b = 0; b < blocks; ++b) base[b + 1] = base[b] + static_cast<std::uint32_t>(scratch[b].size());
    out.neighbors.resize(base[blocks]);
    parallel_blocks(ex, n, blocks, [&](std::size_t begin, std::size_t end, std::size_t b) {
        for (std::size_t i = begin; i < end; ++i) out.offsets[i + 1] += base[b];
        std::copy(scratch[b].begin(), scratch[b].end(), out.neighbors.begin() + base[b]);
    });
}

} // namespace talus
