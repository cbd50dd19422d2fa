#pragma once
// The per-site update is written once, generic over its value type V. It only
// needs V's arithmetic and a way to turn a model coefficient into a V; scalar
// types get that here, SIMD batches and the symbolic GLSL type specialise it.
#include <concepts>

namespace lbl {

template <class V>
struct value_traits;

template <std::floating_point V>
struct value_traits<V> {
    using scalar_type = V;
    static constexpr V constant(double c) { return static_cast<V>(c); }
};

/// A model coefficient as a value of the kernel's type (a literal in generated code).
template <class V>
constexpr V constant(double c) {
    return value_traits<V>::constant(c);
}

}  // namespace lbl
