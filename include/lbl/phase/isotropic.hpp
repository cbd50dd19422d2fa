#pragma once
// Isotropic phase function: every outgoing direction equally likely.
namespace lbl::phase {

struct Isotropic {
    static constexpr bool isotropic = true;
    [[nodiscard]] constexpr double operator()(double /*cos_theta*/) const { return 1.0; }
    [[nodiscard]] constexpr double g() const { return 0.0; }
};

}  // namespace lbl::phase
