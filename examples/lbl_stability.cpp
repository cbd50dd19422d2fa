// lbl-stability: the von Neumann analysis of a lattice model for given
// parameters (analysis/stability.hpp): spectral radius of G(k) over a grid of
// wave vectors, the local oscillation factor, the sign of Lambda's entries,
// and the verdict with its reason.
//
// stdout, one line: verdict=<stable|oscillating|unstable> spectral_radius=...
// worst_k=kx,ky,kz oscillation=... min_entry=...; then "reason: ...".
// Exit status 0 whatever the verdict (the analysis ran), 2 on bad input; the
// seed models refuse settings whose uniform mode grows when they are built,
// so those end with status 2 and the eigenvalue.
#include <chrono>
#include <cstdio>

#include <CLI/CLI.hpp>

#include <lbl/analysis/stability.hpp>

#include "model_options.hpp"
#include "tool.hpp"

int main(int argc, char** argv) {
    CLI::App app{"Von Neumann stability of a lattice model: spectral radius, oscillation, verdict and reason."};
    lbl::tool::ModelOptions model;
    lbl::tool::add_model_options(app, model);
    double density = 1.0;
    int samples = 12;
    app.add_option("--density", density, "medium density the collision acts at, in [0, 1]")->capture_default_str();
    app.add_option("--samples", samples, "wave numbers per lattice axis, in [2, 64]")->capture_default_str();
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-stability", [&] {
        lbl::require_in_range("--density", density, lbl::Range{0.0, 1.0});
        lbl::require_in_range("--samples", samples, lbl::Range{2.0, 64.0});
        return lbl::tool::with_model(model, [&](const auto& collision) {
            const auto start = std::chrono::steady_clock::now();
            const auto r = lbl::analysis::von_neumann(collision, density, samples);
            const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            const char* verdict = lbl::analysis::key(r.verdict);
            std::printf("verdict=%s spectral_radius=%.12g worst_k=%.6g,%.6g,%.6g oscillation=%.12g min_entry=%.12g\n",
                        verdict, r.spectral_radius, r.worst_k[0], r.worst_k[1], r.worst_k[2], r.oscillation,
                        r.min_entry);
            std::printf("reason: %s\n", r.reason.c_str());
            const std::string parameters = lbl::tool::model_parameters(model);
            if (const auto warning = lbl::analysis::stability_warning(r, parameters); !warning.empty())
                std::fprintf(stderr, "lbl-stability: warning: %s\n", warning.c_str());
            using D = typename std::decay_t<decltype(collision)>::descriptor;
            long long modes = 1;
            for (int a = 0; a < D::d; ++a) modes *= samples;
            std::fprintf(stderr, "lbl-stability: %s, %s, density %g: %lld wave vectors in %.3f s\n",
                         std::string(D::name).c_str(), parameters.c_str(), density, modes, seconds);
            return 0;
        });
    });
}
