// lbl-cloud's picture: a camera framing the volume (or the one asked for), the
// ray-marched image of the lit scene, PNG and PFM files.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include <Eigen/Core>

#include <lbl/render/lit_scene.hpp>
#include <lbl/render/renderer.hpp>

#include "cloud_parts.hpp"

namespace lbl::cloud {

namespace {

Eigen::Vector3d vec3(const std::array<double, 3>& v) { return {v[0], v[1], v[2]}; }

}  // namespace

render::Camera camera_for(const ImageOptions& o, const render::SiteBox& dense, const Extents& e, double voxel_size) {
    render::Camera c = render::framing_camera(dense, e, voxel_size, o.width, o.height, o.fov);
    if (o.target) c.target = vec3(*o.target);
    if (o.camera) c.position = vec3(*o.camera);
    c.up = o.camera_up ? vec3(*o.camera_up) : render::default_up(c.target - c.position);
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

void write_image_files(const ImageOptions& o, const render::Image& image, io::OutputSet& outputs) {
    if (!o.output.empty())
        outputs.write(o.output, [&](const std::string& file) { render::write_png(file, image, tone_map(o)); });
    if (!o.pfm.empty()) outputs.write(o.pfm, [&](const std::string& file) { render::write_pfm(file, image); });
}

void check_image_options(const ImageOptions& o) {
    require_in_range("--fov", o.fov, render::Camera::fov_range);
    tone_map(o).validate();
    render_settings(o).validate();
    require_extension("--output", o.output, ".png");
    require_extension("--pfm", o.pfm, ".pfm");
}

void require_extension(const std::string& flag, const std::string& path, const std::string& extension) {
    if (path.empty()) return;
    std::string ext = std::filesystem::path(path).extension().string();  // .PNG as .png
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    std::string name = std::filesystem::path(path).filename().string();
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (name == extension)  // ".png" is a name without an extension to the file system
        throw std::invalid_argument(flag + " " + path + ": the name is the extension alone; give a name before " +
                                    extension + ", e.g. cloud" + extension);
    if (ext != extension)
        throw std::invalid_argument(flag + " " + path + ": the file is written as " + extension.substr(1) +
                                    "; give a name ending in " + extension);
}

bool camera_sees_volume(const render::Camera& camera, const Extents& e, double voxel_size) {
    const render::Volume volume{e, voxel_size, nullptr, nullptr, nullptr};
    return render::view_sees_volume(camera, volume);
}

render::Image render_lit(const ImageOptions& o, const Domain& domain, const render::Camera& camera,
                         const scene::Scene& whole, const scene::Scene& local, const DensityPart& density,
                         const scene::Illumination& light) {
    const render::RenderSettings look = render_settings(o);
    const render::LitScene lit(local, light, look.mode);
    render::Volume volume = lit.volume();
    std::vector<float> sun_transmittance;
    if (!domain.whole() && look.mode == render::InScattering::single_plus_multiple) {
        sun_transmittance = on_local_lattice(
            domain,
            scene::sun_transmittance(domain, &density, light.lattice_medium.medium, whole.sun, whole.voxel_size, true));
        volume.sun_transmittance = sun_transmittance.data();
    }
    return render::render(domain, camera, volume, whole.medium, whole.sun, render::Sky{}, lit.settings(look.step));
}

}  // namespace lbl::cloud
