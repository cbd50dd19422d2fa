// lbl-cloud's volume: a .vdb or .vol file read and resampled, or a generated cumulus.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <stdexcept>

#include <lbl/io/mitsuba_vol.hpp>
#include <lbl/io/resample.hpp>
#include <lbl/scene/cloud_generator.hpp>

#include "cloud_parts.hpp"

namespace lbl::cloud {

namespace {

std::string dims(const Extents& e) {
    return std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz);
}

/// A volume whose up axis is y (Houdini's convention) turned a quarter about x so that y points up
/// along z: new (x, j, k) = old (x, k, nz - 1 - j).
io::GridVolume y_up_to_z_up(const io::GridVolume& in) {
    const Extents& e = in.extents;
    io::GridVolume out = in;
    out.extents = Extents{e.nx, e.nz, e.ny};
    for (long long k = 0; k < e.ny; ++k)
        for (long long j = 0; j < e.nz; ++j)
            for (long long x = 0; x < e.nx; ++x)
                out.values[out.extents.site(x, j, k)] = in.values[e.site(x, k, e.nz - 1 - j)];
    out.bounds = {in.bounds[0], -in.bounds[5], in.bounds[1], in.bounds[3], -in.bounds[2], in.bounds[4]};
    return out;
}

}  // namespace

DensityField<float> load_density(const VolumeOptions& o, std::string& source) {
    if (o.input.empty()) {
        source = "generated cumulus, seed " + std::to_string(o.seed);
        return scene::generate_cloud(scene::cumulus(Extents{o.size, o.size, o.size}, o.seed));
    }
    const std::filesystem::path path(o.input);
    std::string ext = path.extension().string();  // .VOL as .vol
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    io::GridVolume volume;
    // A file that cannot be read is bad input, as a bad flag is: exit status 2.
    try {
        if (ext == ".vdb") volume = read_vdb_volume(o.input, o.grid);
        else if (ext == ".vol") volume = io::read_mitsuba_vol(o.input);
        else throw std::invalid_argument("--input " + o.input + ": unknown volume format '" + ext + "' (.vdb or .vol)");
    } catch (const std::runtime_error& e) {
        throw std::invalid_argument(e.what());
    }
    if (volume.channels != 1)
        throw std::invalid_argument(o.input + ": " + std::to_string(volume.channels) +
                                    " channels; a density needs one");
    volume.values = io::prepare_density(std::move(volume.values), volume.extents, o.normalize, o.input);
    if (o.up == "y") volume = y_up_to_z_up(volume);
    const Extents target = io::lattice_extents_for(volume.extents, o.size);
    source = o.input + " (" + dims(volume.extents) + ")";
    return DensityField<float>(target, io::resample(volume, target));
}

}  // namespace lbl::cloud
