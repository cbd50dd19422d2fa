#pragma once
// Whether a seed model absorbs, as a type. The seed parks absorbed light in
// the rest direction (Lambda_0j = sigma_a) and re-emits it the next step.
// Without absorption nothing enters the rest direction: a rest population
// that starts at 0 stays 0, so a kernel can leave it out (no load, store or
// stream of the rest slot, no rest balance; `leaves_rest_out` below).
#include <concepts>
#include <stdexcept>

#include "lbl/collision/seed_coefficients.hpp"
#include "lbl/core/validate.hpp"

namespace lbl::collision {

/// The general model: any sigma_a in range, the rest direction kept.
struct absorbing {
    static constexpr bool absorbs = true;
};

/// sigma_a = 0 (checked on construction) and the rest direction left out. The lattice's rest
/// populations must start at 0, as a new lattice's do.
struct non_absorbing {
    static constexpr bool absorbs = false;
};

template <class A>
concept Absorption = std::same_as<A, absorbing> || std::same_as<A, non_absorbing>;

template <Absorption A>
void require_absorption(const ScatteringCoefficients& s) {
    if (!A::absorbs && s.sigma_a != 0.0)
        throw std::invalid_argument("sigma_a = " + format_value(s.sigma_a) +
                                    ": the non-absorbing kernel needs sigma_a = 0");
}

}  // namespace lbl::collision

namespace lbl {

/// Whether a collision leaves the rest direction out: it reads no f_0 and keeps a zero f_0 zero,
/// so the step neither loads nor stores it and passes f_0 = 0.
template <class C>
inline constexpr bool leaves_rest_out = [] {
    if constexpr (requires { C::uses_rest; }) return !C::uses_rest;
    else return false;
}();

}  // namespace lbl
