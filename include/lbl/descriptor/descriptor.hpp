#pragma once
// A descriptor is a type holding the compile-time tables of a velocity set:
// dimension d, count q, velocities c_i, the opposite of each direction and the
// isotropic scattering weight of each moving direction. Everything else a
// backend needs (direction class, |c_i|, rest index) is derived here, so a new
// descriptor is one type with those five members.
#include <array>
#include <concepts>
#include <cstddef>
#include <string_view>

namespace lbl {

enum class DirectionClass { rest, axial, diagonal, body_diagonal };

constexpr std::string_view to_string(DirectionClass k) {
    switch (k) {
        case DirectionClass::rest: return "rest";
        case DirectionClass::axial: return "axial";
        case DirectionClass::diagonal: return "diagonal";
        case DirectionClass::body_diagonal: return "body-diagonal";
    }
    return "?";
}

template <class D>
concept DescriptorTables = requires {
    { D::name } -> std::convertible_to<std::string_view>;
    { D::d } -> std::convertible_to<int>;
    { D::q } -> std::convertible_to<int>;
    requires std::same_as<std::remove_cv_t<decltype(D::c)>, std::array<std::array<int, D::d>, D::q>>;
    requires std::same_as<std::remove_cv_t<decltype(D::opposite)>, std::array<int, D::q>>;
    requires std::same_as<std::remove_cv_t<decltype(D::weight)>, std::array<double, D::q>>;
};

template <DescriptorTables D>
constexpr int norm2(int i) {
    int s = 0;
    for (int a = 0; a < D::d; ++a) s += D::c[i][a] * D::c[i][a];
    return s;
}

namespace detail {

// The rules a velocity set must follow for every backend: unit-cube
// velocities, opposites that invert c and come in adjacent pairs (i, i+1), at
// most one rest direction (first), and isotropic weights over the moving
// directions that sum to one.
template <DescriptorTables D>
constexpr bool consistent() {
    if (D::d < 1 || D::d > 3 || D::q < 2) return false;
    int rests = 0;
    double weight_sum = 0.0;
    for (int i = 0; i < D::q; ++i) {
        const int o = D::opposite[i];
        if (o < 0 || o >= D::q || D::opposite[o] != i) return false;
        for (int a = 0; a < D::d; ++a) {
            if (D::c[i][a] < -1 || D::c[i][a] > 1) return false;
            if (D::c[o][a] != -D::c[i][a]) return false;
        }
        if (norm2<D>(i) == 0) {
            if (i != 0 || o != 0 || D::weight[i] != 0.0) return false;
            ++rests;
        } else {
            if (D::weight[i] <= 0.0 || D::weight[o] != D::weight[i]) return false;
            weight_sum += D::weight[i];
        }
        for (int j = 0; j < i; ++j) {
            bool same = true;
            for (int a = 0; a < D::d; ++a) same = same && D::c[i][a] == D::c[j][a];
            if (same) return false;
        }
    }
    for (int i = rests; i < D::q; i += 2)
        if (i + 1 >= D::q || D::opposite[i] != i + 1) return false;
    return rests <= 1 && weight_sum > 1.0 - 1e-12 && weight_sum < 1.0 + 1e-12;
}

}  // namespace detail

/// A velocity set usable by every collision, layout and backend of lbl.
template <class D>
concept Descriptor = DescriptorTables<D> && detail::consistent<D>();

/// Whether the set has a rest direction (index 0), where the seed parks absorbed light.
template <Descriptor D>
inline constexpr bool has_rest = norm2<D>(0) == 0;

template <Descriptor D>
inline constexpr int rest_index = 0;

template <Descriptor D>
inline constexpr std::array<DirectionClass, D::q> direction_class = [] {
    std::array<DirectionClass, D::q> k{};
    for (int i = 0; i < D::q; ++i) k[i] = static_cast<DirectionClass>(norm2<D>(i));
    return k;
}();

/// The velocities with three components each (0 past D::d): the descriptor at run time.
template <Descriptor D>
inline constexpr std::array<std::array<int, 3>, D::q> velocities3 = [] {
    std::array<std::array<int, 3>, D::q> v{};
    for (int i = 0; i < D::q; ++i)
        for (int a = 0; a < D::d; ++a) v[i][a] = D::c[i][a];
    return v;
}();

/// |c_i| in lattice spacings: 0, 1, sqrt(2) or sqrt(3).
template <Descriptor D>
inline constexpr std::array<double, D::q> speed = [] {
    constexpr double root[] = {0.0, 1.0, 1.4142135623730950488, 1.7320508075688772935};
    std::array<double, D::q> s{};
    for (int i = 0; i < D::q; ++i) s[i] = root[norm2<D>(i)];
    return s;
}();

/// Unit direction n_i = c_i / |c_i| along axis a (0 for the rest direction).
template <Descriptor D>
constexpr double unit_direction(int i, int a) {
    return speed<D>[i] == 0.0 ? 0.0 : D::c[i][a] / speed<D>[i];
}

template <Descriptor D>
constexpr double cosine(int i, int j) {
    double s = 0.0;
    for (int a = 0; a < D::d; ++a) s += unit_direction<D>(i, a) * unit_direction<D>(j, a);
    return s;
}

}  // namespace lbl
