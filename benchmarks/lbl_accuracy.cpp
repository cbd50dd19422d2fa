// lbl-accuracy: error against run time. The lattice and finite-difference
// reference solvers on the same diffusion problems, each against the exact
// solution, and the steady-state lighting of the default cloud against a
// solution converged 100 times tighter. Writes one CSV per study and ends with
// a summary line per study.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <omp.h>

#include <lbl/analysis/finite_difference.hpp>
#include <lbl/backend/cpu/stepper.hpp>
#include <lbl/io/atomic_file.hpp>
#include <lbl/kernels/lbl_kernels.hpp>
#include <lbl/lattice.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/sun.hpp>

#include "../examples/tool.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Options {
    std::string output, study = "all";
    bool quick = false;
    int threads = 0;
};

struct Row {
    std::string method;
    long long n;
    double dx, dt;
    long long steps;
    double l2_error, max_error, seconds;
};

void write_rows(const std::string& path, const std::vector<Row>& rows) {
    std::ostringstream s;
    s << "method,n,dx,dt,steps,l2_error,max_error,seconds\n";
    s.precision(9);
    for (const Row& r : rows)
        s << r.method << ',' << r.n << ',' << r.dx << ',' << r.dt << ',' << r.steps << ',' << r.l2_error << ','
          << r.max_error << ',' << r.seconds << '\n';
    lbl::tool::write_text(path, s.str());
}

/// Wall time of `solve` (which sets up and runs one solution), best of up to five runs for the
/// small ones: a run well under a second is at the mercy of timer, cache and scheduler noise.
double best_time(const std::function<void()>& solve) {
    double best = std::numeric_limits<double>::infinity(), total = 0.0;
    for (int repeat = 0; repeat < 5 && (repeat == 0 || total < 1.0); ++repeat) {
        const auto start = Clock::now();
        solve();
        const double s = seconds_since(start);
        best = std::min(best, s);
        total += s;
    }
    return best;
}

/// The finest (last) row of each method, and the time of all of them.
void summarise(const char* study, const std::vector<Row>& rows, double seconds) {
    std::vector<std::string> methods;
    for (const Row& r : rows)
        if (std::find(methods.begin(), methods.end(), r.method) == methods.end()) methods.push_back(r.method);
    std::printf("%s summary (%.1f s in all):", study, seconds);
    for (const std::string& m : methods) {
        const Row* last = nullptr;
        for (const Row& r : rows)
            if (r.method == m) last = &r;
        std::printf(" %s n=%lld L2 %.3g max %.3g in %.3g s;", m.c_str(), last->n, last->l2_error, last->max_error,
                    last->seconds);
    }
    std::printf("\n");
    std::fflush(stdout);
}

// ---------------------------------------------------------------------------------------------
// a. D1Q2: a Gaussian pulse on the periodic unit interval, D = 1, to T = 1/64.

constexpr double d1_length = 1.0, d1_diffusion = 1.0, d1_time = 1.0 / 64.0, d1_variance0 = 0.01;

struct Errors {
    double l2 = 0.0, max = 0.0;
};

/// L2 (with the cell volume as weight, so resolutions compare) and max error of a density field.
template <class Exact>
Errors errors_against(const std::vector<double>& u, double cell, Exact&& exact) {
    Errors e;
    for (std::size_t i = 0; i < u.size(); ++i) {
        const double d = u[i] - exact(i);
        e.l2 += d * d;
        e.max = std::max(e.max, std::abs(d));
    }
    e.l2 = std::sqrt(e.l2 * cell);
    return e;
}

std::vector<double> gaussian_1d(long long n, double variance) {
    const double dx = d1_length / double(n);
    std::vector<double> u(static_cast<std::size_t>(n));
    for (long long i = 0; i < n; ++i)
        u[std::size_t(i)] = lbl::analysis::periodic_gaussian(double(i) * dx, 0.5 * d1_length, variance, d1_length);
    return u;
}

std::vector<Row> study_d1q2(bool quick) {
    // One thread for every method: a line is one row, which the lattice cannot split, and a
    // parallel region per step would only add its fork and join to the time.
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    std::vector<Row> rows;
    const long long largest = quick ? 256 : 4096;
    for (long long n = 32; n <= largest; n *= 2) {
        const double dx = d1_length / double(n);
        const std::vector<double> initial = gaussian_1d(n, d1_variance0);
        const std::vector<double> exact = gaussian_1d(n, d1_variance0 + 2.0 * d1_diffusion * d1_time);
        auto record = [&](const std::string& method, double dt, long long steps, const std::vector<double>& u,
                          double seconds) {
            const Errors e = errors_against(u, dx, [&](std::size_t i) { return exact[i]; });
            rows.push_back({method, n, dx, dt, steps, e.l2, e.max, seconds});
        };

        // The lattice at two continuing fractions: rho = 0.5 (D = 1/2, the plain random walk) and
        // rho = 0.8 (D = 2, four times the time step for the same spacing). tau from formula (5).
        for (double rho : {0.5, 0.8}) {
            const lbl::collision::TwoStream<lbl::D1Q2> collision(rho);
            const double tau = dx * dx * lbl::analysis::diffusion_formula(collision) / d1_diffusion;
            const long long steps = std::llround(d1_time / tau);
            std::vector<double> u(static_cast<std::size_t>(n));
            const double seconds = best_time([&] {
                // Double: at 4096 sites the error is ~1e-6 of the peak, below what float can resolve.
                lbl::Lattice<lbl::D1Q2, lbl::layout::SoA, double> lattice(lbl::Extents{n, 1, 1});
                for (long long i = 0; i < n; ++i)  // equilibrium: half each way, photons per site = u dx
                    lattice.set_site(std::size_t(i),
                                     {0.5 * initial[std::size_t(i)] * dx, 0.5 * initial[std::size_t(i)] * dx});
                for (long long t = 0; t < steps; ++t) lbl::cpu::stream_collide(lattice, collision);
                for (long long i = 0; i < n; ++i) u[std::size_t(i)] = lattice.site_density(std::size_t(i)) / dx;
            });
            char name[32];
            std::snprintf(name, sizeof name, "lbl_rho%.1f", rho);
            record(name, tau, steps, u, seconds);
        }

        {  // FTCS at r = D dt / dx^2 <= 0.4, inside its limit of 1/2.
            const long long steps = std::llround(std::ceil(d1_time * d1_diffusion / (0.4 * dx * dx)));
            const double dt = d1_time / double(steps);
            std::vector<double> u;
            const double seconds = best_time([&] {
                u = initial;
                lbl::analysis::Ftcs1D ftcs(n, d1_diffusion, dx, dt);
                ftcs.advance(u, steps);
            });
            record("ftcs", dt, steps, u, seconds);
        }
        {  // Crank-Nicolson with dt = 2 T dx: dt ~ dx keeps the dt^2 error ~ dx^2.
            const long long steps = n / 2;
            const double dt = d1_time / double(steps);
            std::vector<double> u;
            const double seconds = best_time([&] {
                u = initial;
                lbl::analysis::CrankNicolson1D cn(n, d1_diffusion, dx, dt);
                cn.advance(u, steps);
            });
            record("crank_nicolson", dt, steps, u, seconds);
        }
        const Row& last = rows.back();
        std::fprintf(stderr, "d1q2: n = %lld done (crank_nicolson L2 %.3g)\n", n, last.l2_error);
    }
    omp_set_num_threads(threads);
    return rows;
}

// ---------------------------------------------------------------------------------------------
// b. D3Q19: a Gaussian pulse in the periodic unit cube, the seed's isotropic model at
// sigma_s = 0.9, sigma_a = 0.1 (the lighting medium), D fixed to formula (8), so tau = dx^2.

constexpr double d3_time = 1.0 / 32.0, d3_variance0 = 0.01;

std::vector<double> gaussian_3d(long long n, double variance) {
    const double dx = 1.0 / double(n);
    std::vector<double> g1(static_cast<std::size_t>(n)), u(static_cast<std::size_t>(n * n * n));
    for (long long i = 0; i < n; ++i)
        g1[std::size_t(i)] = lbl::analysis::periodic_gaussian(double(i) * dx, 0.5, variance, 1.0);
    for (long long z = 0; z < n; ++z)
        for (long long y = 0; y < n; ++y)
            for (long long x = 0; x < n; ++x)
                u[std::size_t((z * n + y) * n + x)] = g1[std::size_t(x)] * g1[std::size_t(y)] * g1[std::size_t(z)];
    return u;
}

std::vector<Row> study_d3q19(bool quick) {
    std::vector<Row> rows;
    const lbl::collision::SeedIsotropic<lbl::D3Q19> collision({.sigma_s = 0.9, .sigma_a = 0.1});
    const double diffusion = lbl::analysis::diffusion_formula(collision);  // physical, box length 1
    const auto pi = lbl::analysis::equilibrium<lbl::D3Q19::q>(collision.lambda());
    const long long largest = quick ? 32 : 128;
    for (long long n = 16; n <= largest; n *= 2) {
        const double dx = 1.0 / double(n), cell = dx * dx * dx;
        const std::vector<double> initial = gaussian_3d(n, d3_variance0);
        const std::vector<double> exact = gaussian_3d(n, d3_variance0 + 2.0 * diffusion * d3_time);
        auto record = [&](const std::string& method, double dt, long long steps, const std::vector<double>& u,
                          double seconds) {
            const Errors e = errors_against(u, cell, [&](std::size_t i) { return exact[i]; });
            rows.push_back({method, n, dx, dt, steps, e.l2, e.max, seconds});
        };
        {
            // tau = dx^2 D_lattice / D = dx^2; T / tau = T n^2 is even for n >= 8, as in-place streaming needs.
            const double tau = dx * dx;
            const long long steps = std::llround(d3_time / tau);
            std::vector<double> u(initial.size());
            const double seconds = best_time([&] {
                // Float, the lighting path: its rounding (~1e-7 relative) is far below the error here.
                lbl::Lattice<lbl::D3Q19, lbl::layout::SoA, float, lbl::streaming::in_place> lattice(
                    lbl::Extents{n, n, n});
                std::array<double, lbl::D3Q19::q> f{};
                for (std::size_t s = 0; s < initial.size(); ++s) {
                    for (int i = 0; i < lbl::D3Q19::q; ++i) f[std::size_t(i)] = pi(i) * initial[s] * cell;
                    lattice.set_site(s, f);
                }
                for (long long t = 0; t < steps; ++t) lbl::cpu::stream_collide(lattice, collision);
                std::vector<float> rho;
                lattice.site_densities(rho);
                for (std::size_t s = 0; s < u.size(); ++s) u[s] = double(rho[s]) / cell;
            });
            record("lbl_d3q19", tau, steps, u, seconds);
        }
        {  // 7-point FTCS at r <= 0.15, inside its limit of 1/6 (the lattice's r is D_lattice = 0.227).
            const long long steps = std::llround(std::ceil(d3_time * diffusion / (0.15 * dx * dx)));
            const double dt = d3_time / double(steps);
            std::vector<double> u;
            const double seconds = best_time([&] {
                u = initial;
                lbl::analysis::Ftcs3D ftcs(n, n, n, diffusion, dx, dt);
                ftcs.advance(u, steps);
            });
            record("ftcs7", dt, steps, u, seconds);
        }
        std::fprintf(stderr, "d3q19: n = %lld done (lbl %.2f s, ftcs %.2f s)\n", n, rows[rows.size() - 2].seconds,
                     rows.back().seconds);
    }
    return rows;
}

// ---------------------------------------------------------------------------------------------
// c. Lighting: the default scene of lbl-cloud, its residual, estimated and true error over the run.

struct LightingRow {
    long long steps;
    double seconds, residual, estimated_error, l1_error, max_error;
};

lbl::scene::Scene default_cloud_scene(long long size) {
    lbl::scene::Scene scene;  // lbl-cloud's defaults: cumulus seed 1, sun (1, 0, -1) at 10, sky 0.15
    scene.medium = lbl::scene::Medium{0.9, 0.1, 0.0};
    scene.sun = lbl::scene::Sun{{1.0, 0.0, -1.0}, 10.0};
    scene.sky = 0.15;
    scene.density = lbl::scene::generate_cloud(lbl::scene::cumulus(lbl::Extents{size, size, size}, 1));
    scene.extents = scene.density->extents();
    scene.validate();
    return scene;
}

struct LightingResult {
    std::vector<LightingRow> rows;
    long long reference_steps = 0, min_steps = 0;
    double reference_seconds = 0.0, reference_residual = 0.0;
};

LightingResult study_lighting(bool quick) {
    LightingResult out;
    const lbl::scene::Scene scene = default_cloud_scene(quick ? 24 : 128);
    lbl::scene::SteadyStateSettings steady;  // as light_scene sets it up
    steady.min_steps = std::min(steady.max_steps, lbl::scene::uncollided_steps(scene.extents));
    steady.max_steps = 200000;
    steady.progress = 0;
    const double default_tolerance = steady.tolerance;
    const int k = steady.check_interval;
    out.min_steps = steady.min_steps;
    // The kernel light_scene picks for the scene, on the CPU.
    const lbl::scene::KernelTable kernels = lbl::kernels::lbl_kernels();
    const auto kernel = kernels.make(lbl::scene::choose_kernel(scene, lbl::scene::BackendKind::cpu), scene,
                                     scene.medium, lbl::scene::Device::cpu());
    const std::vector<double> inflow = kernel->inflow(scene.sun, scene.sky);
    {
        // The reference: converged to a residual 100 times below the default tolerance.
        std::vector<float> reference;
        lbl::scene::SteadyStateSettings tight = steady;
        tight.tolerance = default_tolerance / 100.0;
        {
            const auto stepper = kernel->stepper(inflow);
            const auto report = lbl::scene::iterate_to_steady_state(*stepper, tight);
            if (!report.converged) throw std::runtime_error("lighting reference did not converge");
            out.reference_steps = report.steps;
            out.reference_seconds = report.seconds;
            out.reference_residual = report.residual;
            stepper->density(reference);
        }
        double reference_l1 = 0.0, reference_max = 0.0;
        for (float v : reference) {
            reference_l1 += std::abs(double(v));
            reference_max = std::max(reference_max, std::abs(double(v)));
        }
        std::fprintf(stderr, "lighting: reference %lld steps, residual %.3g, %.1f s\n", out.reference_steps,
                     out.reference_residual, out.reference_seconds);

        // The recorded run, with iterate_to_steady_state's residual and estimate, to a residual ten
        // times below the default (the reference is ten times tighter still). The clock leaves out
        // the comparison with the reference.
        {
            const auto stepper = kernel->stepper(inflow);
            std::vector<float> before, now;
            stepper->density(before);
            double seconds = 0.0, previous = std::numeric_limits<double>::quiet_NaN();
            double estimate = std::numeric_limits<double>::quiet_NaN();
            long long steps = 0;
            const double stop = default_tolerance / 10.0;
            while (steps < steady.max_steps) {
                const auto start = Clock::now();
                stepper->advance(k);
                steps += k;
                stepper->density(now);
                const double residual = lbl::scene::relative_change(now, before, k);
                if (previous > 0.0 && residual > 0.0 && residual < previous) {
                    const double ak = residual / previous;  // rate^k, the report's a^k
                    estimate = residual * double(k) * ak / (1.0 - ak);
                }
                previous = residual;
                seconds += seconds_since(start);
                double l1 = 0.0, max = 0.0;
                for (std::size_t s = 0; s < now.size(); ++s) {
                    const double d = std::abs(double(now[s]) - double(reference[s]));
                    l1 += d;
                    max = std::max(max, d);
                }
                out.rows.push_back({steps, seconds, residual, estimate, l1 / reference_l1, max / reference_max});
                std::swap(before, now);
                if (residual <= stop && steps >= steady.min_steps) break;
            }
        }
    }
    return out;
}

void write_lighting(const std::string& path, const std::vector<LightingRow>& rows) {
    std::ostringstream s;
    s << "steps,seconds,residual,estimated_error,l1_error,max_error\n";
    s.precision(9);
    for (const LightingRow& r : rows)
        s << r.steps << ',' << r.seconds << ',' << r.residual << ',' << r.estimated_error << ',' << r.l1_error << ','
          << r.max_error << '\n';
    lbl::tool::write_text(path, s.str());
}

int run(const Options& o) {
    namespace fs = std::filesystem;
    lbl::tool::set_threads(o.threads);
    std::printf("lbl-accuracy: threads %d%s\n", omp_get_max_threads(), o.quick ? ", quick sizes" : "");
    std::error_code ec;
    fs::create_directories(o.output, ec);
    if (!fs::is_directory(o.output))
        throw std::invalid_argument("--output " + o.output + ": cannot create the directory" +
                                    (ec ? ": " + ec.message() : std::string()));
    const auto path = [&](const char* name) { return (fs::path(o.output) / name).string(); };
    const bool all = o.study == "all";
    if (all || o.study == "d1q2") {
        const auto start = Clock::now();
        const auto rows = study_d1q2(o.quick);
        write_rows(path("d1q2.csv"), rows);
        summarise("d1q2", rows, seconds_since(start));
    }
    if (all || o.study == "d3q19") {
        const auto start = Clock::now();
        const auto rows = study_d3q19(o.quick);
        write_rows(path("d3q19.csv"), rows);
        summarise("d3q19", rows, seconds_since(start));
    }
    if (all || o.study == "lighting") {
        const auto start = Clock::now();
        const LightingResult r = study_lighting(o.quick);
        write_lighting(path("lighting.csv"), r.rows);
        lbl::tool::write_text(path("lighting-reference.txt"),
                              "reference_steps=" + std::to_string(r.reference_steps) +
                                  "\nreference_residual=" + lbl::format_value(r.reference_residual) +
                                  "\nreference_seconds=" + lbl::format_value(r.reference_seconds) + "\n");
        // The row where the default tolerance was first met, and the last one.
        const LightingRow* at_default = nullptr;
        for (const LightingRow& row : r.rows)
            if (!at_default && row.residual <= lbl::scene::SteadyStateSettings{}.tolerance && row.steps >= r.min_steps)
                at_default = &row;
        const LightingRow& last = r.rows.back();
        std::printf("lighting summary (%.1f s in all): reference %lld steps in %.1f s;", seconds_since(start),
                    r.reference_steps, r.reference_seconds);
        if (at_default)
            std::printf(" at residual %.3g (step %lld, %.2f s) estimated error %.3g, true L1 %.3g, max %.3g;",
                        at_default->residual, at_default->steps, at_default->seconds, at_default->estimated_error,
                        at_default->l1_error, at_default->max_error);
        std::printf(" finest: residual %.3g (step %lld, %.2f s) estimated %.3g, true L1 %.3g, max %.3g\n",
                    last.residual, last.steps, last.seconds, last.estimated_error, last.l1_error, last.max_error);
    }
    std::printf("wrote %s\n", o.output.c_str());
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "lbl-accuracy: error against run time of the lattice and of finite differences, and the "
        "convergence of the lighting to steady state; writes CSV files"};
    Options o;
    app.add_option("--output", o.output, "Folder for the CSV files (created if missing)")->required();
    app.add_option("--study", o.study, "Which study: d1q2, d3q19, lighting or all")
        ->check(CLI::IsMember({"d1q2", "d3q19", "lighting", "all"}))
        ->capture_default_str();
    app.add_flag("--quick", o.quick, "Small sizes only, a smoke test of a few seconds");
    app.add_option("--threads", o.threads, "CPU threads for the 3-D and lighting studies (0: OpenMP's default)")
        ->capture_default_str();
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-accuracy", [&] { return run(o); });
}
