// lbl-cloud's picture: a camera framing the volume (or the one asked for), the
// ray-marched image of the lit scene, PNG and PFM files.
#include <Eigen/Core>

#include <lbl/render/lit_scene.hpp>
#include <lbl/render/renderer.hpp>

#include "cloud_parts.hpp"

namespace lbl::cloud {

namespace {

Eigen::Vector3d vec3(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }

/// A camera in front of the cloud (looking along +y, up from below and from the left), far enough
/// for the cloud's bounding sphere to fill the view.
render::Camera camera_for(const ImageOptions& o, const scene::Scene& scene) {
    render::Camera c = render::framing_camera(*scene.density, scene.voxel_size, o.width, o.height, o.fov);
    if (o.target) c.target = vec3(*o.target);
    if (o.camera) c.position = vec3(*o.camera);
    c.validate();
    return c;
}

render::ToneMap tone_map(const ImageOptions& o) { return {o.exposure, render::ToneCurve::filmic}; }

render::RenderSettings render_settings(const ImageOptions& o) {
    render::RenderSettings s;
    s.mode = o.light == "lattice" ? render::InScattering::lattice : render::InScattering::single_plus_multiple;
    s.step = o.march_step;
    return s;
}

}  // namespace

void check_image_options(const ImageOptions& o) {
    tone_map(o).validate();
    render_settings(o).validate();
}

bool camera_sees_volume(const ImageOptions& o, const scene::Scene& scene) {
    const render::Volume volume{scene.extents, scene.voxel_size, scene.density->data(), nullptr, nullptr};
    return render::view_sees_volume(camera_for(o, scene), volume);
}

std::vector<std::string> write_images(const ImageOptions& o, const scene::Scene& scene,
                                      const scene::Illumination& light) {
    std::vector<std::string> written;
    if (o.output.empty() && o.pfm.empty()) return written;
    const render::RenderSettings settings = render_settings(o);
    const render::LitScene lit(scene, light, settings.mode);
    const render::Image image = lit.render(camera_for(o, scene), render::Sky{}, settings.step);
    if (!o.output.empty()) {
        render::write_png(o.output, image, tone_map(o));
        written.push_back(o.output);
    }
    if (!o.pfm.empty()) {
        render::write_pfm(o.pfm, image);
        written.push_back(o.pfm);
    }
    return written;
}

}  // namespace lbl::cloud
