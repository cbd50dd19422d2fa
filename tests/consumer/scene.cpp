// Lights a small cloud with kernels compiled by the installed package's lbl_add_kernels.
#include <cstdio>
#include <stdexcept>
#include <string>

#include <lbl/kernels/consumer_kernels.hpp>
#include <lbl/scene/cloud_generator.hpp>
#include <lbl/scene/lighting.hpp>

int main() {
    using namespace lbl;
    scene::Scene sc;
    sc.extents = {16, 16, 16};
    sc.density = scene::generate_cloud(scene::cumulus(sc.extents, 1));
    sc.medium = scene::Medium{0.9, 0.0, 0.0};
    sc.sun = scene::Sun{{1.0, 0.0, -1.0}, 10.0};
    sc.sky = 0.15;
    scene::LightingSettings settings;
    settings.steady.progress = 0;
    const scene::KernelTable table = kernels::consumer_kernels();
    const scene::Illumination light = scene::light_scene(sc, settings, table);
    double total = 0;
    for (float v : light.total) total += v;
    if (!light.report.converged || !(total > 0)) return 1;
    // The table holds only the kernels listed: an anisotropic medium is refused by name.
    sc.medium.g = 0.5;
    try {
        (void)scene::light_scene(sc, settings, table);
        return 1;
    } catch (const std::invalid_argument& e) {
        if (std::string(e.what()).find("no kernel cpu-d3q19-seed_henyey_greenstein") == std::string::npos) return 1;
    }
    std::printf("consumer scene ok: %s, %lld steps\n", light.kernel.c_str(), light.report.steps);
    return 0;
}
