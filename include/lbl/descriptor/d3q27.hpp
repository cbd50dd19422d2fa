#pragma once
// D3Q27: c_0 rest, c_1..c_6 axial, c_7..c_18 the face diagonals (D3Q19's order),
// c_19..c_26 the body diagonals, opposites adjacent. The weights are Lebedev's
// 26-point rule on the unit directions n_i = c_i / |c_i|: 1/21 axial, 4/105
// face diagonal, 9/280 body diagonal. It integrates every polynomial of degree
// <= 7 on the sphere exactly (D3Q19's best, 1/30 and 1/15, stops at 5), and
// its nodes at polar cosines 0, 1/sqrt(3), 1/sqrt(2), 1 resolve half-range
// integrals (the light leaving a surface) better than D3Q19's 0, 1/sqrt(2), 1:
// the semi-infinite albedo-0.8 reflectance of its discrete ordinates is
// within 0.015 of Chandrasekhar's, D3Q19's 0.022 below (docs/theory.md, section 14).
#include "lbl/descriptor/descriptor.hpp"

namespace lbl {

struct D3Q27 {
    static constexpr std::string_view name = "D3Q27";
    static constexpr int d = 3;
    static constexpr int q = 27;
    // clang-format off
    static constexpr std::array<std::array<int, 3>, 27> c{{
        { 0, 0, 0},
        {+1, 0, 0}, {-1, 0, 0}, { 0,+1, 0}, { 0,-1, 0}, { 0, 0,+1}, { 0, 0,-1},
        {+1,+1, 0}, {-1,-1, 0}, {+1,-1, 0}, {-1,+1, 0},
        {+1, 0,+1}, {-1, 0,-1}, {+1, 0,-1}, {-1, 0,+1},
        { 0,+1,+1}, { 0,-1,-1}, { 0,+1,-1}, { 0,-1,+1},
        {+1,+1,+1}, {-1,-1,-1}, {+1,+1,-1}, {-1,-1,+1},
        {+1,-1,+1}, {-1,+1,-1}, {-1,+1,+1}, {+1,-1,-1},
    }};
    static constexpr std::array<int, 27> opposite{
        0, 2, 1, 4, 3, 6, 5, 8, 7, 10, 9, 12, 11, 14, 13, 16, 15, 18, 17,
        20, 19, 22, 21, 24, 23, 26, 25};
    static constexpr double axial_weight = 1.0 / 21.0;
    static constexpr double diagonal_weight = 4.0 / 105.0;
    static constexpr double body_diagonal_weight = 9.0 / 280.0;
    static constexpr std::array<double, 27> weight{
        0.0,
        axial_weight, axial_weight, axial_weight, axial_weight, axial_weight, axial_weight,
        diagonal_weight, diagonal_weight, diagonal_weight, diagonal_weight,
        diagonal_weight, diagonal_weight, diagonal_weight, diagonal_weight,
        diagonal_weight, diagonal_weight, diagonal_weight, diagonal_weight,
        body_diagonal_weight, body_diagonal_weight, body_diagonal_weight, body_diagonal_weight,
        body_diagonal_weight, body_diagonal_weight, body_diagonal_weight, body_diagonal_weight};
    // clang-format on
};

static_assert(Descriptor<D3Q27>);

}  // namespace lbl
