// lbl-slab-table: the plane-parallel slab under collimated normal incidence,
// solved by lbl's physical model on D3Q27 and D3Q19, by the seed's model, by
// Monte Carlo and by discrete ordinates (the "exact" column), for every
// combination of optical thickness, albedo and Henyey-Greenstein g. One CSV row
// per case (--output), a markdown table (--markdown) and a summary of the errors
// against the exact solution on stderr (docs/validation.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <omp.h>

#include <lbl/io/atomic_file.hpp>
#include <lbl/problems/slab.hpp>
#include <lbl/reference/monte_carlo.hpp>
#include <lbl/reference/slab_ordinates.hpp>

#include "../examples/tool.hpp"

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Entries further than this from the exact value are marked in the markdown table.
constexpr double mark_threshold = 0.01;

struct Options {
    std::string output = "-", markdown;
    std::vector<double> taus{0.5, 1, 2, 4, 8, 16}, albedos{0.5, 0.9, 0.99, 1}, gs{0, 0.5, 0.85};
    long long photons = 2000000;
    long long seed = 1;
    bool quick = false;
    int threads = 0;
};

/// --quick: a few small cases and fewer photons, except where the flags name them.
void apply_quick(Options& o, const CLI::App& app) {
    if (!o.quick) return;
    if (!app.count("--tau")) o.taus = {0.5, 2};
    if (!app.count("--albedo")) o.albedos = {0.9};
    if (!app.count("--g")) o.gs = {0, 0.85};
    if (!app.count("--photons")) o.photons = 100000;
}

struct Row {
    double tau, albedo, g;
    lbl::reference::SlabSolution exact;
    double exact_seconds = 0;
    lbl::scene::SlabSolution d3q27, d3q19, seed;
    lbl::reference::SlabResult mc;
    bool mc_agrees = false;  // R and T both within 3 standard errors of exact
};

Row solve_row(double tau, double albedo, double g, const Options& o) {
    Row r{tau, albedo, g, {}, 0, {}, {}, {}, {}, false};
    auto start = Clock::now();
    r.exact = lbl::reference::slab_ordinates(tau, albedo, g);
    r.exact_seconds = seconds_since(start);

    // A lattice that fails (an instability the guard stops) is one failed entry, not a lost table.
    auto lattice = [&](const lbl::scene::SlabProblem& p, const char* name) {
        try {
            return lbl::scene::solve_slab(p);
        } catch (const std::invalid_argument&) {
            throw;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "lbl-slab-table: %s at tau %g albedo %g g %g failed: %s\n", name, tau, albedo, g,
                         e.what());
            lbl::scene::SlabSolution failed;
            failed.R = failed.T = failed.T_direct = std::numeric_limits<double>::quiet_NaN();
            failed.converged = false;
            return failed;
        }
    };
    lbl::scene::SlabProblem p{tau, albedo, g};
    r.d3q27 = lattice(p, "D3Q27");
    p.lattice = lbl::scene::LatticeKind::d3q19;
    r.d3q19 = lattice(p, "D3Q19");
    p.model = lbl::scene::Model::seed;
    r.seed = lattice(p, "seed");

    lbl::reference::Budget budget;
    budget.samples = o.photons;
    budget.seed = static_cast<std::uint64_t>(o.seed);
    r.mc = lbl::reference::slab(tau, albedo, g, budget);
    r.mc_agrees = std::abs(r.mc.R.value - r.exact.R) <= 3 * r.mc.R.standard_error &&
                  std::abs(r.mc.T.value - r.exact.T) <= 3 * r.mc.T.standard_error;
    return r;
}

std::string csv(const std::vector<Row>& rows) {
    std::ostringstream s;
    s << "tau,albedo,g,exact_R,exact_T,exact_T_direct,exact_seconds";
    for (const char* m : {"d3q27", "d3q19", "seed"})
        for (const char* c : {"R", "T", "T_direct", "error", "cells", "steps", "seconds", "converged"})
            s << ',' << m << '_' << c;
    s << ",mc_R,mc_R_se,mc_T,mc_T_se,mc_T_direct,mc_T_direct_se,mc_photons,mc_seconds,mc_within_3se\n";
    s.precision(9);
    for (const Row& r : rows) {
        s << r.tau << ',' << r.albedo << ',' << r.g << ',' << r.exact.R << ',' << r.exact.T << ',' << r.exact.T_direct
          << ',' << r.exact_seconds;
        for (const lbl::scene::SlabSolution* m : {&r.d3q27, &r.d3q19, &r.seed})
            s << ',' << m->R << ',' << m->T << ',' << m->T_direct << ',' << m->error << ',' << m->cells << ','
              << m->steps << ',' << m->seconds << ',' << (m->converged ? 1 : 0);
        s << ',' << r.mc.R.value << ',' << r.mc.R.standard_error << ',' << r.mc.T.value << ',' << r.mc.T.standard_error
          << ',' << r.mc.T_direct.value << ',' << r.mc.T_direct.standard_error << ',' << r.mc.samples << ','
          << r.mc.seconds << ',' << (r.mc_agrees ? 1 : 0) << '\n';
    }
    return s.str();
}

std::string fixed(double v, int digits) {
    char b[32];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return b;
}

/// "R / T" with 4 digits, each in bold when it misses the exact value by more than the threshold.
std::string pair(double R, double T, const lbl::reference::SlabSolution& exact) {
    auto one = [](double v, double ref) {
        const std::string t = fixed(v, 4);
        return std::abs(v - ref) > mark_threshold ? "**" + t + "**" : t;
    };
    return one(R, exact.R) + " / " + one(T, exact.T);
}

std::string seconds(double s) {
    char b[32];
    std::snprintf(b, sizeof b, s < 10 ? "%.2g" : "%.0f", s);
    return b;
}

/// The errors of one method against the exact column.
struct Stats {
    const char* name;
    double max_R = 0, max_T = 0, sum_R = 0, sum_T = 0, seconds = 0;
    const Row* worst_R = nullptr;
    const Row* worst_T = nullptr;
    int marked = 0;  // rows with R or T off by more than the threshold
    int failed = 0;  // rows the method has no result for; left out of the errors
    int counted = 0;
    void add(const Row& r, double R, double T, double s) {
        seconds += s;
        if (std::isnan(R) || std::isnan(T)) {
            ++failed;
            return;
        }
        ++counted;
        const double eR = std::abs(R - r.exact.R), eT = std::abs(T - r.exact.T);
        if (!worst_R || eR > max_R) max_R = eR, worst_R = &r;
        if (!worst_T || eT > max_T) max_T = eT, worst_T = &r;
        sum_R += eR;
        sum_T += eT;
        if (eR > mark_threshold || eT > mark_threshold) ++marked;
    }
};

std::string where(const Row* r) {
    if (!r) return "-";
    std::ostringstream s;
    s << "tau " << r->tau << ", albedo " << r->albedo << ", g " << r->g;
    return s.str();
}

std::string summary(const std::vector<Row>& rows, double exact_seconds) {
    std::vector<Stats> stats{{"D3Q27"}, {"D3Q19"}, {"seed"}, {"MC"}};
    int agree = 0;
    for (const Row& r : rows) {
        stats[0].add(r, r.d3q27.R, r.d3q27.T, r.d3q27.seconds);
        stats[1].add(r, r.d3q19.R, r.d3q19.T, r.d3q19.seconds);
        stats[2].add(r, r.seed.R, r.seed.T, r.seed.seconds);
        stats[3].add(r, r.mc.R.value, r.mc.T.value, r.mc.seconds);
        agree += r.mc_agrees ? 1 : 0;
    }
    std::ostringstream s;
    char b[512];
    for (const Stats& m : stats) {
        const double n = std::max(m.counted, 1);
        std::snprintf(b, sizeof b,
                      "  %-5s |R - exact| max %.3g mean %.3g, |T - exact| max %.3g mean %.3g; %d of %zu rows off by "
                      "> %g; %.3g s\n",
                      m.name, m.max_R, m.sum_R / n, m.max_T, m.sum_T / n, m.marked, rows.size(), mark_threshold,
                      m.seconds);
        s << b << "        worst R at " << where(m.worst_R) << "; worst T at " << where(m.worst_T);
        if (m.failed > 0) s << "; " << m.failed << " rows failed (left out)";
        s << '\n';
    }
    double estimate = 0;
    for (const Row& r : rows) estimate = std::max({estimate, r.d3q27.error, r.d3q19.error});
    std::snprintf(b, sizeof b,
                  "  MC within 3 standard errors of exact (R and T): %d of %zu rows\n"
                  "  exact (discrete ordinates) %.3g s; largest lbl error estimate (extrapolation) %.3g\n",
                  agree, rows.size(), exact_seconds, estimate);
    s << b;
    return s.str();
}

std::string markdown(const std::vector<Row>& rows, const Options& o, const std::string& summary_text) {
    std::ostringstream s;
    s << "| tau | albedo | g | exact R / T | D3Q27 R / T | s | D3Q19 R / T | s | seed R / T | s "
      << "| MC R / T | 3 se | s |\n"
      << "|---:|---:|---:|---|---|---:|---|---:|---|---:|---|:---:|---:|\n";
    for (const Row& r : rows) {
        auto lbl_cells = [&](const lbl::scene::SlabSolution& m) {
            if (std::isnan(m.R)) return std::string("**failed** | ") + seconds(m.seconds);
            return pair(m.R, m.T, r.exact) + (m.converged ? "" : " (not converged)") + " | " + seconds(m.seconds);
        };
        s << "| " << r.tau << " | " << r.albedo << " | " << r.g << " | " << fixed(r.exact.R, 4) << " / "
          << fixed(r.exact.T, 4) << " | " << lbl_cells(r.d3q27) << " | " << lbl_cells(r.d3q19) << " | "
          << lbl_cells(r.seed) << " | " << pair(r.mc.R.value, r.mc.T.value, r.exact) << " | "
          << (r.mc_agrees ? "yes" : "**no**") << " | " << seconds(r.mc.seconds) << " |\n";
    }
    s << "\nBold: more than " << mark_threshold << " from the exact value. \"3 se\": the Monte Carlo R and T "
      << "both lie within three standard errors of the exact values (" << o.photons << " photons per row, seed "
      << o.seed << "). Times in seconds, " << omp_get_max_threads() << " thread(s).\n\n```\n"
      << summary_text << "```\n";
    return s.str();
}

int run(Options o) {
    lbl::require_in_range("--threads", o.threads, lbl::Range{0.0, 4096.0});
    lbl::require_positive("--photons", o.photons);
    lbl::require_in_range("--seed", double(o.seed), lbl::Range{0.0, lbl::infinity});
    if (o.taus.empty() || o.albedos.empty() || o.gs.empty())
        throw std::invalid_argument("no cases: --tau, --albedo and --g need a value each");
    // Every case is checked before the first is solved.
    for (double tau : o.taus)
        for (double albedo : o.albedos)
            for (double g : o.gs) lbl::scene::SlabProblem{tau, albedo, g}.validate();
    lbl::tool::require_text_output("--output", o.output);
    lbl::tool::require_text_output("--markdown", o.markdown);
    if (o.threads > 0) omp_set_num_threads(o.threads);

    const std::size_t total = o.taus.size() * o.albedos.size() * o.gs.size();
    std::fprintf(stderr, "lbl-slab-table: %zu cases, %lld photons each, threads %d%s\n", total, o.photons,
                 omp_get_max_threads(), o.quick ? ", quick" : "");
    std::vector<Row> rows;
    rows.reserve(total);
    const auto start = Clock::now();
    for (double tau : o.taus)
        for (double albedo : o.albedos)
            for (double g : o.gs) {
                const auto row_start = Clock::now();
                rows.push_back(solve_row(tau, albedo, g, o));
                const Row& r = rows.back();
                std::fprintf(stderr,
                             "[%zu/%zu] tau %g albedo %g g %g: exact R %.4f T %.4f; D3Q27 %.4f %.4f; MC %.4f %.4f%s "
                             "(%.1f s)\n",
                             rows.size(), total, tau, albedo, g, r.exact.R, r.exact.T, r.d3q27.R, r.d3q27.T,
                             r.mc.R.value, r.mc.T.value, r.mc_agrees ? "" : " (MC beyond 3 se)",
                             seconds_since(row_start));
                for (const auto* m : {&r.d3q27, &r.d3q19, &r.seed})
                    if (!m->converged && !std::isnan(m->R))
                        std::fprintf(stderr, "lbl-slab-table: warning: a lattice did not reach its steady state\n");
            }
    double exact_seconds = 0;
    for (const Row& r : rows) exact_seconds += r.exact_seconds;
    const std::string text = summary(rows, exact_seconds);
    lbl::tool::write_text(o.output, csv(rows));
    if (!o.markdown.empty()) lbl::tool::write_text(o.markdown, markdown(rows, o, text));
    std::fprintf(stderr, "slab table summary (%.1f s in all, %zu rows):\n%s", seconds_since(start), rows.size(),
                 text.c_str());
    // The table keeps a failed lattice as one marked entry, but the run is not a success.
    int failed = 0, unconverged = 0;
    for (const Row& r : rows)
        for (const auto* m : {&r.d3q27, &r.d3q19, &r.seed}) {
            failed += std::isnan(m->R) || std::isnan(m->T) ? 1 : 0;
            unconverged += !m->converged && !std::isnan(m->R) ? 1 : 0;
        }
    if (failed > 0 || unconverged > 0) {
        std::fprintf(stderr, "lbl-slab-table: error: %d lattice solves failed and %d did not converge\n", failed,
                     unconverged);
        return 1;
    }
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{
        "lbl-slab-table: R and T of a slab under collimated normal incidence from lbl (D3Q27, D3Q19, the "
        "seed's model), Monte Carlo and discrete ordinates, over tau x albedo x g"};
    Options o;
    app.add_option("--output", o.output, "CSV file, one row per case (-: stdout)")->capture_default_str();
    app.add_option("--markdown", o.markdown, "Markdown table and summary to this file");
    app.add_option("--tau", o.taus, "Optical thicknesses")->capture_default_str();
    app.add_option("--albedo", o.albedos, "Single-scattering albedos")->capture_default_str();
    app.add_option("--g", o.gs, "Henyey-Greenstein asymmetries")->capture_default_str();
    app.add_option("--photons", o.photons, "Monte Carlo photons per case")->capture_default_str();
    app.add_option("--seed", o.seed, "Monte Carlo seed")->capture_default_str();
    app.add_flag("--quick", o.quick, "Four small cases and 1e5 photons (unless given), a smoke test of a few seconds");
    app.add_option("--threads", o.threads, "CPU threads (0: OpenMP's default)")->capture_default_str();
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    apply_quick(o, app);
    return lbl::tool::run("lbl-slab-table", [&] { return run(o); });
}
