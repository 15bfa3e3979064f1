#pragma once
// How the checkers name a particle in a message: its index and its stable id.
#include <span>
#include <string>
#include <type_traits>

#include "talus/core/fields.hpp"

namespace talus::check {

template <class Store>
std::string who(const Store& s, std::size_t i) {
    return "particle " + std::to_string(i) + " (id " + std::to_string(s.template get<field::id>()[i]) + ")";
}

template <class Real>
constexpr const char* real_name() {
    return std::is_same_v<Real, float> ? "float" : "double";
}

} // namespace talus::check
