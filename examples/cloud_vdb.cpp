// lbl-cloud's OpenVDB files: a density grid read, the light field written.
// OpenVDB's headers are most of lbl-cloud's build, and these run once a run:
// their own file, built at -O1 (examples/CMakeLists.txt).
#include <array>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#if LBL_WITH_OPENVDB
#include <lbl/io/openvdb.hpp>
#endif

#include "cloud_parts.hpp"

namespace lbl::cloud {

bool has_openvdb() {
#if LBL_WITH_OPENVDB
    return true;
#else
    return false;
#endif
}

#if !LBL_WITH_OPENVDB
[[noreturn]] static void no_openvdb(const std::string& path) {
    throw missing_part("--input " + path + ": this build reads no .vdb files", "OpenVDB",
                       "libopenvdb-dev and libboost-iostreams-dev");
}
#endif

io::GridVolume read_vdb_volume([[maybe_unused]] const std::string& path, [[maybe_unused]] const std::string& grid) {
#if LBL_WITH_OPENVDB
    return io::read_vdb(path, grid);
#else
    no_openvdb(path);
#endif
}

VolumeFile read_vdb_file([[maybe_unused]] const std::string& path, [[maybe_unused]] const std::string& grid) {
#if LBL_WITH_OPENVDB
    const io::VdbActiveBox box = io::read_vdb_box(path, grid);
    return {box.extents, box.index};
#else
    no_openvdb(path);
#endif
}

std::vector<float> read_vdb_part([[maybe_unused]] const std::string& path, [[maybe_unused]] const std::string& grid,
                                 [[maybe_unused]] const VolumeFile& f, [[maybe_unused]] const Region& part) {
#if LBL_WITH_OPENVDB
    return io::read_vdb_part(path, grid, io::VdbActiveBox{f.vdb_box, f.extents}, part);
#else
    no_openvdb(path);
#endif
}

void write_light_vdb([[maybe_unused]] const std::string& path, [[maybe_unused]] const scene::Scene& scene,
                     [[maybe_unused]] const scene::Illumination& light, [[maybe_unused]] const LatticePart* part) {
#if LBL_WITH_OPENVDB
    // The sites written: all, or a part's owned box of its local lattice.
    const Extents& e = scene.extents;
    const Extents written = part ? part->owned : e;
    auto values = [&](const std::vector<float>& v, std::vector<float>& kept) {
        if (!part) return std::span<const float>(v.data(), v.size());
        kept.resize(written.sites());
        for (long long z = 0; z < written.nz; ++z)
            for (long long y = 0; y < written.ny; ++y)
                for (long long x = 0; x < written.nx; ++x)
                    kept[written.site(x, y, z)] = v[e.site(x + part->begin[0], y + part->begin[1], z + part->begin[2])];
        return std::span<const float>(kept.data(), kept.size());
    };
    const std::vector<float> scattered = light.scattered();
    const auto flux = light.scattered_flux();
    std::vector<std::vector<float>> kept(6);
    const std::array<long long, 3> origin = part ? part->origin : std::array<long long, 3>{0, 0, 0};
    std::vector<io::VdbGrid> grids{
        {"density", written, scene.voxel_size, values(scene.density->values(), kept[0]), origin},
        {"light", written, scene.voxel_size, values(light.total, kept[1]), origin},
        {"light_scattered", written, scene.voxel_size, values(scattered, kept[2]), origin}};
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
        if (!flux[std::size_t(k)].empty())
            grids.push_back({std::string("light_scattered_flux_") + axes[k], written, scene.voxel_size,
                             values(flux[std::size_t(k)], kept[std::size_t(3 + k)]), origin});
    io::write_vdb(path, grids);
#else
    throw missing_part("--vdb: this build writes no .vdb files", "OpenVDB", "libopenvdb-dev and libboost-iostreams-dev");
#endif
}

}  // namespace lbl::cloud
