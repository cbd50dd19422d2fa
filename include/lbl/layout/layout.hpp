#pragma once
// A layout maps (site, direction) to a position in one population buffer.
// Sites are numbered x fastest: site = (z * ny + y) * nx + x.
#include <concepts>
#include <cstddef>
#include <string_view>

namespace lbl {

template <class L>
concept Layout = requires(std::size_t site, int i, std::size_t sites) {
    { L::name } -> std::convertible_to<std::string_view>;
    { L::template index<19>(site, i, sites) } -> std::same_as<std::size_t>;
    { L::template buffer_size<19>(sites) } -> std::same_as<std::size_t>;
};

}  // namespace lbl
