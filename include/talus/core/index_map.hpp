#pragma once
// Renumbering of particles: entry i of an index_map is the new index of old particle i, or
// removed_index for a particle that is gone. An empty map means "numbering unchanged".
#include <cstdint>
#include <limits>
#include <vector>

namespace talus {

/// Marks an index removed by compaction.
inline constexpr std::uint32_t removed_index = std::numeric_limits<std::uint32_t>::max();

using index_map = std::vector<std::uint32_t>;

} // namespace talus
