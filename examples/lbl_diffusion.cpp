// lbl-diffusion: runs a pulse on D1Q2 or D3Q19 and compares the diffusion
// coefficient measured from its variance growth with formula (5) or (8) and
// with the Green-Kubo value computed from the collision's Lambda.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <omp.h>

#include <lbl/analysis/stability.hpp>
#include <lbl/lattice.hpp>
#if LBL_WITH_GL
#include <lbl/backend/gl/stream_collide.hpp>
#endif

#include "model_options.hpp"
#include "tool.hpp"

namespace {

struct Options {
    lbl::tool::ModelOptions model;
    std::optional<long long> size_flag, steps_flag;
    long long size = 0, steps = 0;
    std::string layout = "soa", precision = "float", backend = "cpu", gl_platform = "osmesa";
    std::string dump_shaders;
    int threads = 0;
};

/// The file --dump-shaders writes the generated shader to.
std::string shader_path(const Options& o) { return o.dump_shaders + "/stream_collide.comp"; }

/// D is measured from the variance growth between steps/2 and steps; until the slowest transient
/// mode has died out the variance carries it, and D_measured with it (docs/theory.md, section 9).
void warn_if_unsettled(const Options& o, const lbl::analysis::StabilityReport& stability) {
    const long long settle = lbl::analysis::steps_to_decay(stability.transient);
    if (settle < 0) {
        std::fprintf(stderr,
                     "lbl-diffusion: warning: the slowest transient mode (factor %.9g per step) does not decay; "
                     "D_measured carries it at any --steps\n",
                     stability.transient);
    } else if (o.steps / 2 < settle) {
        std::fprintf(stderr,
                     "lbl-diffusion: warning: D is measured from step %lld (steps / 2), but the slowest transient "
                     "mode decays only by a factor %.9g per step and needs %lld steps to fall to 1e-3, so "
                     "D_measured is biased by it: use --steps %lld or more\n",
                     o.steps / 2, stability.transient, settle, 2 * settle);
    }
}

template <class Collision>
int run(const Options& o, const Collision& collision, std::optional<double> formula) {
    using D = typename Collision::descriptor;
    const long long n = o.size;
    const lbl::Extents extents = D::d == 1 ? lbl::Extents{n, 1, 1} : lbl::Extents{n, n, n};
    const double numeric = lbl::analysis::diffusion_numeric(collision);
    const double spread = std::sqrt(2.0 * numeric * static_cast<double>(o.steps));
    if (5.0 * spread > 0.5 * static_cast<double>(n))
        std::fprintf(stderr,
                     "lbl-diffusion: warning: the pulse (sd %.3g sites after %lld steps) reaches the lattice edges "
                     "(%lld sites); wrap-around biases D_measured. Use a larger --size or fewer --steps.\n",
                     spread, o.steps, n);
    auto measure = [&]<class L, class T>() {
        if (o.backend == "cpu") return lbl::cpu::measure_diffusion<L, T>(collision, extents, o.steps / 2, o.steps);
#if LBL_WITH_GL
        if constexpr (std::is_same_v<T, float>) {
            if (!o.dump_shaders.empty()) {
                const std::string path = shader_path(o);
                lbl::tool::write_text(
                    path, lbl::glsl::stream_collide_shader<L>(collision, extents, lbl::Boundaries::periodic(), false));
                std::fprintf(stderr, "lbl-diffusion: wrote %s\n", path.c_str());
            }
            const auto context = lbl::gl::Context::create(o.gl_platform);
            std::fprintf(stderr, "lbl-diffusion: GL %s on %s\n", context.version().c_str(), context.renderer().c_str());
            return lbl::analysis::measure_diffusion<L, T>(
                collision, extents, o.steps / 2, o.steps, [&](auto& lattice, long long steps) {
                    lbl::gl::Solver<L, Collision> gpu(context, collision, lattice);
                    gpu.step(static_cast<int>(steps));
                    gpu.download(lattice);
                });
        }
#endif
        throw std::logic_error("unreachable: the backend was checked with the flags");
    };
    const auto start = std::chrono::steady_clock::now();
    lbl::analysis::PulseMeasurement m;
    if (o.layout == "aos" && o.precision == "float") m = measure.template operator()<lbl::layout::AoS, float>();
    else if (o.layout == "aos") m = measure.template operator()<lbl::layout::AoS, double>();
    else if (o.precision == "float") m = measure.template operator()<lbl::layout::SoA, float>();
    else m = measure.template operator()<lbl::layout::SoA, double>();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    // The anisotropic model has no closed form: its line leaves D_formula out.
    std::printf("D_measured=%.9g", m.mean_diffusion);
    if (formula) std::printf(" D_formula=%.9g", *formula);
    std::printf(" D_numeric=%.9g\n", numeric);
    std::string versus_formula;
    if (formula) {
        char text[64];
        std::snprintf(text, sizeof text, ", vs formula %.2e", std::abs(m.mean_diffusion - *formula) / *formula);
        versus_formula = text;
    }
    std::fprintf(stderr,
                 "lbl-diffusion: %s %lld^%d sites, %lld steps, %s %s %s: %.3f s, relative error vs Green-Kubo %.2e%s, "
                 "mass drift %.2e\n",
                 std::string(D::name).c_str(), n, D::d, o.steps, o.backend.c_str(), o.layout.c_str(),
                 o.precision.c_str(), seconds, std::abs(m.mean_diffusion - numeric) / numeric, versus_formula.c_str(),
                 std::abs(m.mass_end - m.mass_start) / m.mass_start);
    return 0;
}

/// Where the Green-Kubo sum keeps its digits: the parameters' distance from pure reversal.
std::string measurable_range(const lbl::tool::ModelOptions& model) {
    return model.model == "d1q2" ? "D can be computed for rho above about 3e-8"
                                 : "D can be computed for sigma_t = sigma_s + sigma_a below about 2 - 6e-8";
}

int dispatch(Options o) {
    const bool line = o.model.model == "d1q2";
    o.size = o.size_flag.value_or(line ? 4096 : 64);
    o.steps = o.steps_flag.value_or(line ? 2000 : 60);
    lbl::require_positive("--size", o.size);
    if (o.backend == "gl") {
#if !LBL_WITH_GL
        throw std::invalid_argument(
            "--backend gl: this build has no GL backend (OSMesa was not found when it was configured: install "
            "libosmesa6-dev and pkg-config, e.g. with scripts/install-deps, then configure and build again); "
            "or use --backend cpu");
#endif
        if (o.precision != "float")
            throw std::invalid_argument("--backend gl computes in float; --precision double needs --backend cpu");
    } else if (!o.dump_shaders.empty()) {
        throw std::invalid_argument("--dump-shaders needs --backend gl");
    }
    if (!o.dump_shaders.empty()) lbl::tool::require_text_output("--dump-shaders", shader_path(o));
    if (o.steps < 2) throw std::invalid_argument("--steps = " + std::to_string(o.steps) + " must be at least 2");

    return lbl::tool::with_model(o.model, [&](const auto& c) {
        const std::string parameters = lbl::tool::model_parameters(o.model);
        const auto stability = lbl::analysis::require_stable(c, parameters);
        if (const auto warning = lbl::analysis::stability_warning(stability, parameters); !warning.empty())
            std::fprintf(stderr, "lbl-diffusion: warning: %s\n", warning.c_str());
        try {
            (void)lbl::analysis::diffusion_numeric(c);
        } catch (const std::invalid_argument& e) {
            throw std::invalid_argument(parameters + ": " + e.what() + " (" + measurable_range(o.model) + ")");
        }
        warn_if_unsettled(o, stability);
        // Formula (8) is for the isotropic model; the anisotropic one is checked against Green-Kubo alone.
        if constexpr (requires { lbl::analysis::diffusion_formula(c); })
            return run(o, c, std::optional<double>(lbl::analysis::diffusion_formula(c)));
        else return run(o, c, std::optional<double>());
    });
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "Measure the diffusion limit of a lattice model from a pulse, against formula (5)/(8) and Green-Kubo."};
    Options o;
    lbl::tool::add_model_options(app, o.model);
    app.add_option("--size", o.size_flag, "sites per edge [4096 for d1q2, 64 for d3q19]");
    app.add_option("--steps", o.steps_flag, "steps; D is measured between steps/2 and steps [2000, 60]");
    app.add_option("--layout", o.layout, "aos or soa")->check(CLI::IsMember({"aos", "soa"}))->capture_default_str();
    app.add_option("--precision", o.precision, "float or double")
        ->check(CLI::IsMember({"float", "double"}))
        ->capture_default_str();
    app.add_option("--threads", o.threads, "OpenMP threads (0: all)")->check(CLI::NonNegativeNumber);
    app.add_option("--backend", o.backend, "cpu, or gl (generated compute shaders on OSMesa)")
        ->check(CLI::IsMember({"cpu", "gl"}))
        ->capture_default_str();
    app.add_option("--dump-shaders", o.dump_shaders, "with --backend gl: write the generated shader into this folder")
        ->check(CLI::ExistingDirectory);
    app.add_option("--gl", o.gl_platform, "GL context for --backend gl: osmesa (software) or egl (headless device)")
        ->check(CLI::IsMember({"osmesa", "egl"}))
        ->capture_default_str();
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-diffusion", [&] {
        lbl::tool::set_threads(o.threads);
        return dispatch(o);
    });
}
