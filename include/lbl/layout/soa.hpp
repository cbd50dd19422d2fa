#pragma once
// Structure of arrays: one contiguous array per direction (direction-major),
// so neighbouring sites of one direction are adjacent in memory.
#include "lbl/layout/layout.hpp"

namespace lbl::layout {

struct SoA {
    static constexpr std::string_view name = "SoA";
    template <int Q>
    static constexpr std::size_t index(std::size_t site, int i, std::size_t sites) {
        return static_cast<std::size_t>(i) * sites + site;
    }
    template <int Q>
    static constexpr std::size_t buffer_size(std::size_t sites) { return sites * Q; }
};

static_assert(Layout<SoA>);

}  // namespace lbl::layout
