#pragma once
// The walls of a scene, grouped by shape so that each group is a tight loop over one type (no
// virtual calls). Every wall gets a stable id in the order it was added; per-wall material pairs
// and history are indexed by that id.
#include <cstdint>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "talus/core/vec.hpp"

namespace talus {

template <template <class, int> class... Walls>
struct boundary_set {
    template <class Real, int Dim>
    class bound {
    public:
        template <class Wall>
        struct entry {
            Wall shape;
            std::uint32_t id;
        };

        template <class Wall>
        static constexpr bool holds = (std::is_same_v<Wall, Walls<Real, Dim>> || ...);

        template <class Wall>
        std::uint32_t add(const Wall& w) {
            static_assert(holds<Wall>, "this wall shape is not in the scene's boundary_set: add its template to "
                                       "boundary_set<...> (and check that its Real and Dim match the simulation)");
            const auto id = static_cast<std::uint32_t>(count_++);
            auto& group = std::get<std::vector<entry<Wall>>>(groups_);
            locator_.push_back({group_index<Wall>(), static_cast<std::uint32_t>(group.size())});
            group.push_back({w, id});
            return id;
        }

        std::size_t size() const { return count_; }

        /// Calls f(shape) for the wall with this id: one switch over the shapes, no virtual call.
        template <class F>
        void visit(std::uint32_t id, F&& f) const {
            const location at = locator_[id];
            visit_at(at, f, std::index_sequence_for<Walls<Real, Dim>...>{});
        }

        /// Calls f(shape, id) for every wall, one shape group at a time.
        template <class F>
        void for_each(F&& f) const {
            std::apply([&](const auto&... group) { (visit_group(group, f), ...); }, groups_);
        }

        /// The wall with this id, if it has the shape Wall; nullptr otherwise.
        template <class Wall>
        Wall* find(std::uint32_t id) {
            for (auto& e : std::get<std::vector<entry<Wall>>>(groups_)) {
                if (e.id == id) return &e.shape;
            }
            return nullptr;
        }

    private:
        struct location {
            std::uint32_t group;
            std::uint32_t index;
        };

        template <class Wall, std::size_t... I>
        static constexpr std::uint32_t group_index_impl(std::index_sequence<I...>) {
            std::uint32_t found = 0;
            ((std::is_same_v<Wall, Walls<Real, Dim>> ? (found = static_cast<std::uint32_t>(I), 0) : 0), ...);
            return found;
        }
        template <class Wall>
        static constexpr std::uint32_t group_index() {
            return group_index_impl<Wall>(std::index_sequence_for<Walls<Real, Dim>...>{});
        }

        template <class F, std::size_t... I>
        void visit_at([[maybe_unused]] location at, [[maybe_unused]] F& f, std::index_sequence<I...>) const {
            ((at.group == I ? (f(std::get<I>(groups_)[at.index].shape), 0) : 0), ...);
        }

        template <class Group, class F>
        static void visit_group(const Group& group, F& f) {
            for (const auto& e : group) f(e.shape, e.id);
        }

        std::tuple<std::vector<entry<Walls<Real, Dim>>>...> groups_;
        std::vector<location> locator_;
        std::size_t count_ = 0;
    };
};

/// A scene with no walls.
using no_boundaries = boundary_set<>;

} // namespace talus
