// lbl-cloud's lighting: scene::light_scene on this process's part, compiled with
// the optimised parts (the sun's march and the residuals run here).
#include <lbl/scene/lighting.hpp>

#include "cloud_parts.hpp"

namespace lbl::cloud {

scene::Illumination light_part(const Domain& domain, const scene::Scene& local, const DensityPart& density,
                               const scene::LightingSettings& settings, const scene::KernelTable& kernels,
                               const scene::Device& device, scene::Communication* communication) {
    return scene::light_scene(domain, local, &density, settings, kernels, device, communication);
}

}  // namespace lbl::cloud
