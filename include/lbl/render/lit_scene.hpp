#pragma once
// A lit scene as the renderer takes it: the volume with the lattice's light
// (all of it for InScattering::lattice, its scattered part for
// single_plus_multiple), by direction where the lighting kept it, and the
// medium the lattice ran (truncated, scene/truncation.hpp) for the settings.
#include <optional>
#include <vector>

#include "lbl/render/renderer.hpp"
#include "lbl/scene/lighting.hpp"
#include "lbl/scene/scene.hpp"

namespace lbl::render {

class LitScene {
public:
    /// `scene` and `light` must outlive this; the fields derived from them (the scattered light) are its own.
    LitScene(const scene::Scene& scene, const scene::Illumination& light, InScattering mode)
        : scene_(&scene), lattice_medium_(light.lattice_medium.medium), mode_(mode) {
        const bool lattice_only = mode == InScattering::lattice;
        if (lattice_only) {
            volume_.lattice_light = light.total.data();
        } else {
            scattered_ = light.scattered();
            volume_.lattice_light = scattered_.data();
        }
        if (light.directional.size() == light.directions.velocities.size() * scene.extents.sites() &&
            !light.directional.empty()) {
            angular_.velocities = light.directions.velocities;
            angular_.weights = light.directions.weights;
            if (lattice_only) {
                angular_.values = light.directional.data();
            } else {
                scattered_directional_ = light.scattered_directional();
                angular_.values = scattered_directional_.data();
            }
            volume_.angular = &angular_;
        }
        volume_.extents = scene.extents;
        volume_.voxel_size = scene.voxel_size;
        volume_.density = scene.density ? scene.density->data() : nullptr;
    }
    LitScene(const LitScene&) = delete;
    LitScene& operator=(const LitScene&) = delete;

    [[nodiscard]] const Volume& volume() const { return volume_; }
    /// Render settings of this lighting: its mode, the lattice's medium, the march step.
    [[nodiscard]] RenderSettings settings(double step = RenderSettings{}.step) const {
        return RenderSettings(mode_, step, lattice_medium_);
    }
    [[nodiscard]] Image render(const Camera& camera, const Sky& sky, double step = RenderSettings{}.step) const {
        return lbl::render::render(camera, volume_, scene_->medium, scene_->sun, sky, settings(step));
    }

private:
    const scene::Scene* scene_;
    scene::Medium lattice_medium_;
    InScattering mode_;
    std::vector<float> scattered_;
    Buffer<float> scattered_directional_;
    AngularLight angular_;
    Volume volume_;
};

}  // namespace lbl::render
