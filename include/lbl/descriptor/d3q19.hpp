#pragma once
// D3Q19 in the seed's order: c_0 rest, c_1..c_6 axial, c_7..c_18 the face
// diagonals, opposites adjacent. Weights are the seed's 1/12 and 1/24; as
// discrete ordinates of the sphere (the physical model) the directions take
// 1/30 and 1/15 instead, which integrate every fourth moment too
// (phase/discrete_ordinates.hpp).
#include "lbl/descriptor/descriptor.hpp"

namespace lbl {

struct D3Q19 {
    static constexpr std::string_view name = "D3Q19";
    static constexpr int d = 3;
    static constexpr int q = 19;
    // clang-format off
    static constexpr std::array<std::array<int, 3>, 19> c{{
        { 0, 0, 0},
        {+1, 0, 0}, {-1, 0, 0}, { 0,+1, 0}, { 0,-1, 0}, { 0, 0,+1}, { 0, 0,-1},
        {+1,+1, 0}, {-1,-1, 0}, {+1,-1, 0}, {-1,+1, 0},
        {+1, 0,+1}, {-1, 0,-1}, {+1, 0,-1}, {-1, 0,+1},
        { 0,+1,+1}, { 0,-1,-1}, { 0,+1,-1}, { 0,-1,+1},
    }};
    static constexpr std::array<int, 19> opposite{
        0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15, 18, 17};
    static constexpr double axial_weight = 1.0 / 12.0;
    static constexpr double diagonal_weight = 1.0 / 24.0;
    static constexpr std::array<double, 19> weight{
        0.0,
        axial_weight, axial_weight, axial_weight, axial_weight, axial_weight, axial_weight,
        diagonal_weight, diagonal_weight, diagonal_weight, diagonal_weight,
        diagonal_weight, diagonal_weight, diagonal_weight, diagonal_weight,
        diagonal_weight, diagonal_weight, diagonal_weight, diagonal_weight};
    static constexpr std::array<double, 19> ordinate_weight{
        0.0,
        1/30.0, 1/30.0, 1/30.0, 1/30.0, 1/30.0, 1/30.0,
        1/15.0, 1/15.0, 1/15.0, 1/15.0, 1/15.0, 1/15.0,
        1/15.0, 1/15.0, 1/15.0, 1/15.0, 1/15.0, 1/15.0};
    // clang-format on
};

static_assert(Descriptor<D3Q19>);

}  // namespace lbl
