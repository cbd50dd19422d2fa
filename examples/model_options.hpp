#pragma once
// The lattice-model flags the model tools share (lbl-diffusion, lbl-stability):
// --model d1q2 --rho, or --model d3q19 --sigma-s --sigma-a [--g], and the one
// place that turns them into a collision.
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include <lbl/collision/seed_anisotropic.hpp>
#include <lbl/collision/seed_isotropic.hpp>
#include <lbl/collision/two_stream.hpp>
#include <lbl/core/validate.hpp>
#include <lbl/descriptor/d1q2.hpp>
#include <lbl/descriptor/d3q19.hpp>

namespace lbl::tool {

struct ModelOptions {
    std::string model = "d3q19";
    std::optional<double> rho, sigma_s, sigma_a, g;
};

inline void add_model_options(CLI::App& app, ModelOptions& o) {
    app.add_option("--model", o.model, "d1q2 (two-stream, eq. 1) or d3q19 (seed model, eqs. 6-7)")
        ->check(CLI::IsMember({"d1q2", "d3q19"}))
        ->capture_default_str();
    app.add_option("--rho", o.rho, "D1Q2 continuing fraction, in (0, 1) [0.5]");
    app.add_option("--sigma-s", o.sigma_s, "D3Q19 scattering per step, sigma_s >= 0 [0.9]");
    app.add_option("--sigma-a", o.sigma_a, "D3Q19 absorption per step, sigma_a >= 0, sigma_t in (0, 2) [0.1]");
    app.add_option("--g", o.g, "D3Q19 Henyey-Greenstein asymmetry in (-1, 1) (anisotropic model)");
}

/// The model's parameters as text, for messages: "rho = 0.5" or "sigma_s = 0.9, sigma_a = 0.1, g = 0.7".
inline std::string model_parameters(const ModelOptions& o) {
    if (o.model == "d1q2") return "rho = " + format_value(o.rho.value_or(0.5));
    std::string p = "sigma_s = " + format_value(o.sigma_s.value_or(0.9)) +
                    ", sigma_a = " + format_value(o.sigma_a.value_or(0.1));
    if (o.g) p += ", g = " + format_value(*o.g);
    return p;
}

/// Calls fn(collision) with the collision the flags name; refuses flags of the other model.
template <class Fn>
decltype(auto) with_model(const ModelOptions& o, Fn&& fn) {
    if (o.model == "d1q2") {
        if (o.sigma_s || o.sigma_a || o.g)
            throw std::invalid_argument("--sigma-s, --sigma-a and --g apply to --model d3q19 only");
        return fn(collision::TwoStream<D1Q2>(o.rho.value_or(0.5)));
    }
    if (o.rho) throw std::invalid_argument("--rho applies to --model d1q2 only");
    const ScatteringCoefficients s{o.sigma_s.value_or(0.9), o.sigma_a.value_or(0.1)};
    if (o.g) return fn(collision::SeedAnisotropic<D3Q19>(s, phase::HenyeyGreenstein(*o.g)));
    return fn(collision::SeedIsotropic<D3Q19>(s));
}

}  // namespace lbl::tool
