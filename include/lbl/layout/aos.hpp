#pragma once
// Array of structures: the q populations of a site are adjacent, as in the
// seed's textures (all directional densities of a site together).
#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct AoS {
    static constexpr std::string_view name = "AoS";
    template <int Q>
    static constexpr std::size_t index(std::size_t site, int i, std::size_t /*sites*/) {
        return site * Q + static_cast<std::size_t>(i);
    }
    template <int Q>
    static constexpr std::size_t buffer_size(std::size_t sites) { return sites * Q; }
};

static_assert(Layout<AoS>);

}  // namespace lbl::layout
