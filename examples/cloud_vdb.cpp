// lbl-cloud's OpenVDB files: a density grid read, the light field written.
// OpenVDB's headers are most of lbl-cloud's build, and these run once a run:
// their own file, built at -O1 (examples/CMakeLists.txt).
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

io::GridVolume read_vdb_volume([[maybe_unused]] const std::string& path, [[maybe_unused]] const std::string& grid) {
#if LBL_WITH_OPENVDB
    return io::read_vdb(path, grid);
#else
    throw std::invalid_argument("--input " + path + ": this build reads no .vdb files (OpenVDB was not found)");
#endif
}

void write_light_vdb([[maybe_unused]] const std::string& path, [[maybe_unused]] const scene::Scene& scene,
                     [[maybe_unused]] const scene::Illumination& light) {
#if LBL_WITH_OPENVDB
    const auto values = [](const std::vector<float>& v) { return std::span<const float>(v.data(), v.size()); };
    const std::vector<float> scattered = light.scattered();
    const auto flux = light.scattered_flux();
    std::vector<io::VdbGrid> grids{{"density", scene.extents, scene.voxel_size, values(scene.density->values())},
                                   {"light", scene.extents, scene.voxel_size, values(light.total)},
                                   {"light_scattered", scene.extents, scene.voxel_size, values(scattered)}};
    const char* axes[3] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k)
        if (!flux[std::size_t(k)].empty())
            grids.push_back({std::string("light_scattered_flux_") + axes[k], scene.extents, scene.voxel_size,
                             values(flux[std::size_t(k)])});
    io::write_vdb(path, grids);
#else
    throw std::invalid_argument("--vdb: this build writes no .vdb files (OpenVDB was not found)");
#endif
}

}  // namespace lbl::cloud
