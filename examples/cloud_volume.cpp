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

enum class FileFormat { vdb, vol };

/// The file's format, from its extension (any case); flags that do not fit it refused.
FileFormat file_format(const VolumeOptions& o) {
    std::string ext = std::filesystem::path(o.input).extension().string();  // .VOL as .vol
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".vdb") return FileFormat::vdb;
    if (ext == ".vol" && !o.grid.empty())
        throw std::invalid_argument("--grid " + o.grid + ": " + o.input + " is a .vol file, which has no named grids");
    if (ext == ".vol") return FileFormat::vol;
    throw std::invalid_argument("--input " + o.input + ": unknown volume format '" + ext + "' (.vdb or .vol)");
}

/// A file that cannot be read is bad input, as a bad flag is: exit status 2.
template <class F>
auto reading(F&& read) {
    try {
        return read();
    } catch (const std::runtime_error& e) {
        throw std::invalid_argument(e.what());
    }
}

void require_one_channel(const VolumeOptions& o, int channels) {
    if (channels != 1)
        throw std::invalid_argument(o.input + ": " + std::to_string(channels) + " channels; a density needs one");
}

/// The volume's extents once turned z-up.
Extents turned(const VolumeOptions& o, const Extents& e) { return o.up == "y" ? Extents{e.nx, e.nz, e.ny} : e; }

/// The file's voxels that resampling onto the lattice sites `sites` reads.
Region file_box(const VolumeOptions& o, const VolumeFile& f, const Region& sites) {
    const Extents volume = turned(o, f.extents);
    const Region box = io::source_box(volume, io::lattice_extents_for(volume, o.size), sites);
    return o.up == "y" ? io::y_up_box(box, f.extents) : box;
}

}  // namespace

DensityField<float> load_density(const VolumeOptions& o, std::string& source,
                                 const std::function<void(const Extents&)>& before) {
    if (o.input.empty()) {
        source = generated_cloud_name(o.seed);
        before(Extents{o.size, o.size, o.size});
        return scene::generate_cloud(scene::cumulus(Extents{o.size, o.size, o.size}, o.seed));
    }
    const FileFormat format = file_format(o);
    io::GridVolume volume = reading(
        [&] { return format == FileFormat::vdb ? read_vdb_volume(o.input, o.grid) : io::read_mitsuba_vol(o.input); });
    require_one_channel(o, volume.channels);
    volume.values = io::prepare_density(std::move(volume.values), volume.extents, o.normalize, o.input);
    if (o.up == "y") volume = io::y_up_to_z_up(volume);
    const Extents target = io::lattice_extents_for(volume.extents, o.size);
    before(target);
    source = o.input + " (" + dims(volume.extents) + ")";
    return DensityField<float>(target, io::resample(volume, target));
}

VolumeFile read_volume_file(const VolumeOptions& o) {
    const FileFormat format = file_format(o);
    VolumeFile f;
    reading([&] {
        if (format == FileFormat::vdb) {
            f = read_vdb_file(o.input, o.grid);
        } else {
            const io::GridVolume header = io::read_mitsuba_vol_header(o.input);
            require_one_channel(o, header.channels);
            f.extents = header.extents;
        }
        return 0;
    });
    return f;
}

Extents lattice_extents(const VolumeOptions& o, const VolumeFile& f) {
    return io::lattice_extents_for(turned(o, f.extents), o.size);
}

std::string file_source(const VolumeOptions& o, const VolumeFile& f) {
    return o.input + " (" + dims(turned(o, f.extents)) + ")";
}

DensityFilePart read_density_part(const VolumeOptions& o, const VolumeFile& f, const Region& sites) {
    DensityFilePart part;
    part.box = file_box(o, f, sites);
    part.values = reading([&] {
        return file_format(o) == FileFormat::vdb ? read_vdb_part(o.input, o.grid, f, part.box)
                                                 : io::read_mitsuba_vol_part(o.input, part.box);
    });
    part.largest = io::density_maximum(part.values, part.box, o.normalize, o.input);
    return part;
}

std::vector<float> density_from_part(const VolumeOptions& o, const VolumeFile& f, const Region& sites,
                                     DensityFilePart part, float largest) {
    if (o.normalize && largest > 0.0f)
        for (float& v : part.values) v /= largest;
    Region box = part.box;
    if (o.up == "y") part.values = io::y_up_to_z_up(part.values, f.extents, part.box, box);
    const Extents volume = turned(o, f.extents);
    return io::resample_part(std::move(part.values), volume, box, io::lattice_extents_for(volume, o.size), sites);
}

double density_part_bytes(const VolumeOptions& o, const VolumeFile& f, const Region& sites) {
    // The part read, its turned copy and a resampled pass, and the result.
    return sizeof(float) * (3.0 * double(file_box(o, f, sites).extents().sites()) + double(sites.extents().sites()));
}

}  // namespace lbl::cloud
