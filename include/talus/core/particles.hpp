#pragma once
// The particle store: struct-of-arrays, one contiguous array per field, holding exactly the
// fields named in its field list. Asking for a field it does not hold is a compile error. Fields
// are handed out as views (std::span): a view can read and write values but cannot resize one
// field away from the others, so the arrays stay one value per particle. A view is of one moment:
// after particles are added or removed, take it again (the array may have moved or shrunk). Stages see the store
// through a store_view (core/field_access.hpp) that grants only the access they declared.
#include <cstddef>
#include <cstdint>
#include <span>
#include <tuple>
#include <vector>

#include "talus/core/execution.hpp"
#include "talus/core/fields.hpp"
#include "talus/core/index_map.hpp"
#include "talus/core/type_list.hpp"

namespace talus {

namespace detail {
template <class Field, class T>
struct field_array {
    std::vector<T> data;
};
} // namespace detail

template <class Real, int Dim, class Fields>
class particle_store;

template <class Real, int Dim, class... Fields>
class particle_store<Real, Dim, type_list<Fields...>> {
public:
    using real_type = Real;
    static constexpr int dim = Dim;
    using fields = type_list<Fields...>;

    template <class Field>
    static constexpr bool has = contains_v<Field, fields>;

    template <class Field>
    using value_type = typename Field::template value_type<Real, Dim>;

    template <class Field>
    std::span<value_type<Field>> get() {
        static_assert(has<Field>, "this particle store does not hold the requested field: "
                                  "declare it in the fields of the policy that uses it");
        return std::get<array_of<Field>>(arrays_).data;
    }
    template <class Field>
    std::span<const value_type<Field>> get() const {
        static_assert(has<Field>, "this particle store does not hold the requested field: "
                                  "declare it in the fields of the policy that uses it");
        return std::get<array_of<Field>>(arrays_).data;
    }

    /// Replaces one field's values whole (a checkpoint being read). The sizes may disagree until
    /// every field has been set: a state that is put back is checked first (simulation::restore_state).
    template <class Field>
    void assign(std::vector<value_type<Field>> values) {
        static_assert(has<Field>, "this particle store does not hold the requested field");
        std::get<array_of<Field>>(arrays_).data = std::move(values);
    }
    /// How many values one field holds; equal to size() in every store a simulation runs.
    template <class Field>
    std::size_t field_size() const {
        return std::get<array_of<Field>>(arrays_).data.size();
    }

    std::size_t size() const { return std::get<0>(arrays_).data.size(); }
    bool empty() const { return size() == 0; }

    void reserve(std::size_t n) { (std::get<array_of<Fields>>(arrays_).data.reserve(n), ...); }

    /// Appends one particle with every field zero; returns its index.
    std::size_t push_back_zero() {
        (std::get<array_of<Fields>>(arrays_).data.push_back(zero_value<value_type<Fields>>()), ...);
        return size() - 1;
    }

    /// Keeps the particles with keep[i] true, preserving order. Returns the map from old index to
    /// new index (removed_index for the particles that were dropped).
    index_map compact(const std::vector<char>& keep) {
        index_map map(size(), removed_index);
        std::uint32_t next = 0;
        for (std::size_t i = 0; i < keep.size(); ++i) {
            if (keep[i]) map[i] = next++;
        }
        (compact_array(std::get<array_of<Fields>>(arrays_).data, keep, next), ...);
        return map;
    }

    /// Reorders the particles: new particle k is old particle order[k] (order is a permutation).
    /// Each field is copied once through a spare array, in parallel (each k is one thread's).
    void permute(const std::vector<std::uint32_t>& order, const execution& ex) {
        (permute_array(std::get<array_of<Fields>>(arrays_).data, order, ex), ...);
    }

    /// Bytes of per-particle state: the sum over the fields this store holds.
    static constexpr std::size_t bytes_per_particle() { return (sizeof(value_type<Fields>) + ... + 0); }
private:
    template <class Field>
    using array_of = detail::field_array<Field, value_type<Field>>;

    template <class T>
    static void permute_array(std::vector<T>& a, const std::vector<std::uint32_t>& order, const execution& ex) {
        std::vector<T> next(a.size());
        parallel_for(ex, a.size(), [&](std::size_t k) { next[k] = a[order[k]]; });
        a.swap(next);
    }

    template <class T>
    static void compact_array(std::vector<T>& a, const std::vector<char>& keep, std::size_t n) {
        std::size_t next = 0;
        for (std::size_t i = 0; i < a.size(); ++i) {
            if (keep[i]) a[next++] = a[i];
        }
        a.resize(n);
    }

    std::tuple<array_of<Fields>...> arrays_;
};

} // namespace talus
