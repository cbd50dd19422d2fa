// lbl-phase: what the Henyey-Greenstein phase becomes on a lattice. For each g,
// the discrete mean cosine of the column-normalised redistribution per source
// direction class, and the Green-Kubo D of the seed's anisotropic model.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include <lbl/lattice.hpp>

#include "tool.hpp"

int main(int argc, char** argv) {
    CLI::App app{"Discrete mean cosine of the lattice Henyey-Greenstein phase (D3Q19, seed normalisation)."};
    std::vector<double> gs{-0.9, -0.5, 0.0, 0.3, 0.5, 0.7, 0.85, 0.9, 0.95, 0.99};
    double sigma_s = 0.9, sigma_a = 0.1;
    app.add_option("--g", gs, "asymmetry values in (-1, 1)");
    app.add_option("--sigma-s", sigma_s, "scattering per step for the D column")->capture_default_str();
    app.add_option("--sigma-a", sigma_a, "absorption per step for the D column")->capture_default_str();
    if (const auto status = lbl::tool::parse(app, argc, argv)) return *status;
    return lbl::tool::run("lbl-phase", [&] {
        const auto start = std::chrono::steady_clock::now();
        for (double g : gs)
            lbl::collision::SeedAnisotropic<lbl::D3Q19>({sigma_s, sigma_a}, lbl::phase::HenyeyGreenstein(g));
        // D grows as 1 / (sigma_s + sigma_a): a medium that barely interacts may have none a double
        // holds, refused before the table (which is computed whole before it is printed).
        auto finite_d = [&](double d) {
            if (std::isfinite(d) && d > 0.0) return d;
            throw std::invalid_argument(
                "--sigma-s " + lbl::format_value(sigma_s) + " and --sigma-a " + lbl::format_value(sigma_a) +
                " give no diffusion coefficient double precision resolves (D = " + lbl::format_value(d) +
                "); give a larger sigma_s + sigma_a");
        };
        const lbl::collision::SeedIsotropic<lbl::D3Q19> isotropic({sigma_s, sigma_a});
        const double formula = finite_d(lbl::analysis::diffusion_formula(isotropic));
        struct Row {
            double g, axial, diagonal, d;
        };
        std::vector<Row> rows;
        for (double g : gs) {
            const lbl::phase::HenyeyGreenstein hg(g);
            const lbl::collision::SeedAnisotropic<lbl::D3Q19> c({sigma_s, sigma_a}, hg);
            rows.push_back({g, lbl::analysis::discrete_mean_cosine<lbl::D3Q19>(hg, lbl::DirectionClass::axial),
                            lbl::analysis::discrete_mean_cosine<lbl::D3Q19>(hg, lbl::DirectionClass::diagonal),
                            finite_d(lbl::analysis::diffusion_numeric(c))});
        }
        // The table's error estimate: at g = 0 the model is the isotropic one, whose Green-Kubo D
        // formula (8) gives in closed form; on stderr, so stdout stays a table.
        const lbl::collision::SeedAnisotropic<lbl::D3Q19> g0({sigma_s, sigma_a}, lbl::phase::HenyeyGreenstein(0.0));
        const double error = std::abs(finite_d(lbl::analysis::diffusion_numeric(g0)) - formula) / formula;
        std::printf(
            "| g | discrete g, axial source | discrete g, diagonal source | D (Green-Kubo), sigma_s=%g sigma_a=%g |\n",
            sigma_s, sigma_a);
        std::printf("|---|---|---|---|\n");
        for (const Row& r : rows) std::printf("| %g | %.6f | %.6f | %.6f |\n", r.g, r.axial, r.diagonal, r.d);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::fprintf(
            stderr, "lbl-phase: %zu values of g in %.3f s; Green-Kubo D at g = 0 vs formula (8): relative error %.2e\n",
            gs.size(), seconds, error);
        return 0;
    });
}
