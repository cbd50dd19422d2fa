#pragma once
// D1Q2: the seed's 1-D two-stream model, f+ and f- (no rest direction).
#include "lbl/descriptor/descriptor.hpp"

namespace lbl {

struct D1Q2 {
    static constexpr std::string_view name = "D1Q2";
    static constexpr int d = 1;
    static constexpr int q = 2;
    static constexpr std::array<std::array<int, 1>, 2> c{{{+1}, {-1}}};
    static constexpr std::array<int, 2> opposite{1, 0};
    static constexpr std::array<double, 2> weight{0.5, 0.5};
};

static_assert(Descriptor<D1Q2>);

}  // namespace lbl
