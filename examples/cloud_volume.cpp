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

DensityField<float> load_density(const VolumeOptions& o, std::string& source,
                                 const std::function<void(const Extents&)>& before) {
    if (o.input.empty()) {
        source = "generated cumulus, seed " + std::to_string(o.seed);
        before(Extents{o.size, o.size, o.size});
        return scene::generate_cloud(scene::cumulus(Extents{o.size, o.size, o.size}, o.seed));
    }
    const std::filesystem::path path(o.input);
    std::string ext = path.extension().string();  // .VOL as .vol
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    io::GridVolume volume;
    // A file that cannot be read is bad input, as a bad flag is: exit status 2.
    try {
        if (ext == ".vdb") volume = read_vdb_volume(o.input, o.grid);
        else if (ext == ".vol" && !o.grid.empty())
            throw std::invalid_argument("--grid " + o.grid + ": " + o.input +
                                        " is a .vol file, which has no named grids");
        else if (ext == ".vol") volume = io::read_mitsuba_vol(o.input);
        else throw std::invalid_argument("--input " + o.input + ": unknown volume format '" + ext + "' (.vdb or .vol)");
    } catch (const std::runtime_error& e) {
        throw std::invalid_argument(e.what());
    }
    if (volume.channels != 1)
        throw std::invalid_argument(o.input + ": " + std::to_string(volume.channels) +
                                    " channels; a density needs one");
    volume.values = io::prepare_density(std::move(volume.values), volume.extents, o.normalize, o.input);
    if (o.up == "y") volume = io::y_up_to_z_up(volume);
    const Extents target = io::lattice_extents_for(volume.extents, o.size);
    before(target);
    source = o.input + " (" + dims(volume.extents) + ")";
    return DensityField<float>(target, io::resample(volume, target));
}

}  // namespace lbl::cloud
