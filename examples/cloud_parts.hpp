#pragma once
// lbl-cloud's parts, each its own translation unit so that a change to one
// rebuilds only it: the volume (reading, generating: cloud_volume.cpp), its
// OpenVDB files (cloud_vdb.cpp), the lighting (cloud_light.cpp) and the picture
// (camera, renderer, image files: cloud_image.cpp); lbl_cloud.cpp holds the flags, cloud_run.cpp the run, in one
// process or on each MPI rank (cloud_mpi.cpp: what differs over ranks).
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <lbl/core/domain.hpp>
#include <lbl/core/extents.hpp>

#include "cloud_options.hpp"

#include <lbl/core/density_field.hpp>
#include <lbl/io/atomic_file.hpp>
#include <lbl/io/mitsuba_vol.hpp>
#include <lbl/render/camera.hpp>
#include <lbl/render/image.hpp>
#include <lbl/render/renderer.hpp>
#include <lbl/scene/lighting.hpp>
#include <lbl/scene/scene.hpp>

namespace lbl::cloud {

/// "nx x ny x nz", as the messages and the summary give extents.
inline std::string dims(const Extents& e) {
    return std::to_string(e.nx) + " x " + std::to_string(e.ny) + " x " + std::to_string(e.nz);
}


/// How the summary names the generated cloud.
inline std::string generated_cloud_name(std::uint64_t seed) {
    return "generated cumulus, seed " + std::to_string(seed);
}
/// The density field: read and resampled, or generated; `source` says which. `before` is called
/// with the lattice's extents before the field is made (the memory check).
DensityField<float> load_density(const VolumeOptions& o, std::string& source,
                                 const std::function<void(const Extents&)>& before);
/// A volume file as each MPI rank reads its part of it: the volume's extents as the file holds
/// them (before --up y turns it) and, for a .vdb file, its grid's active index box.
struct VolumeFile {
    Extents extents;
    std::array<std::int32_t, 6> vdb_box{};
};
/// The file's header (a .vdb grid's active box), checked as load_density checks the file.
VolumeFile read_volume_file(const VolumeOptions& o);
/// The lattice for the file's volume (turned where --up y), as load_density makes it.
Extents lattice_extents(const VolumeOptions& o, const VolumeFile& f);
/// How the summary names a volume file of lattice `lattice`.
std::string file_source(const VolumeOptions& o, const VolumeFile& f);
/// One part of the density read from a file: the voxels (as the file holds them) that resampling
/// onto some lattice sites reads, checked (io::density_maximum), and their largest value.
struct DensityFilePart {
    Region box;
    std::vector<float> values;
    float largest = 0.0f;
};
/// Reads the voxels the density over the lattice sites `sites` reads, and nothing else.
DensityFilePart read_density_part(const VolumeOptions& o, const VolumeFile& f, const Region& sites);
/// The density over the lattice sites `sites` from their part of the file, given the largest value
/// of every part's (the whole volume's, which --normalize divides by): load_density's values there,
/// bit for bit.
std::vector<float> density_from_part(const VolumeOptions& o, const VolumeFile& f, const Region& sites,
                                     DensityFilePart part, float largest);
/// The bytes read_density_part and density_from_part hold at the most.
double density_part_bytes(const VolumeOptions& o, const VolumeFile& f, const Region& sites);
/// Whether this build reads and writes .vdb files (cloud_vdb.cpp, as the three below).
bool has_openvdb();
/// The error for a flag that needs an optional part this build lacks: `what` (e.g. "--vdb: this
/// build writes no .vdb files"), the part that was not found and the Debian packages to install.
std::invalid_argument missing_part(const std::string& what, const std::string& part, const std::string& packages);
/// One float or double grid of a .vdb file, dense (io::read_vdb).
io::GridVolume read_vdb_volume(const std::string& path, const std::string& grid);
/// A .vdb grid's active index box and the volume's extents over it (io::read_vdb_box).
VolumeFile read_vdb_file(const std::string& path, const std::string& grid);
/// The values over a part of a .vdb grid's volume (io::read_vdb_part).
std::vector<float> read_vdb_part(const std::string& path, const std::string& grid, const VolumeFile& f,
                                 const Region& part);
/// The sites of a rank's block within its local lattice: `owned` sites from `begin` on, at `origin`
/// in the whole lattice.
struct LatticePart {
    std::array<long long, 3> begin{0, 0, 0}, origin{0, 0, 0};
    Extents owned;
};
/// The light field as OpenVDB float grids: density, light, light_scattered and, where the
/// lighting kept the light by direction, light_scattered_flux_x, _y, _z (Illumination::scattered_flux);
/// of a part of the lattice only where `part` is given, placed where it lies in the whole.
void write_light_vdb(const std::string& path, const scene::Scene& scene, const scene::Illumination& light,
                     const LatticePart* part = nullptr);


/// Refuses image settings the renderer cannot use, and image names of another format (before the
/// long part).
void check_image_options(const ImageOptions& o);
/// Refuses a non-empty output path not ending in `extension` (any case), naming the flag.
void require_extension(const std::string& flag, const std::string& path, const std::string& extension);
/// The camera the options ask for, framing by default the box of the dense sites of a lattice
/// of extents e.
render::Camera camera_for(const ImageOptions& o, const render::SiteBox& dense, const Extents& e, double voxel_size);
/// Whether a camera sees a lattice's box.
bool camera_sees_volume(const render::Camera& camera, const Extents& e, double voxel_size);
render::RenderSettings render_settings(const ImageOptions& o);
/// Lights one part of the scene over `domain` (scene::light_scene; cloud_light.cpp).
scene::Illumination light_part(const Domain& domain, const scene::Scene& local, const DensityPart& density,
                               const scene::LightingSettings& settings, const scene::KernelTable& kernels,
                               const scene::Device& device, scene::Communication* communication);
/// The image of one part of a lit scene over `domain`, composed on rank 0 (the others get an empty
/// one): `local` is the part's scene and `density` the density two sites around its block.
render::Image render_lit(const ImageOptions& o, const Domain& domain, const render::Camera& camera,
                         const scene::Scene& whole, const scene::Scene& local, const DensityPart& density,
                         const scene::Illumination& light);
/// Writes an image as the PNG and PFM asked for, into `outputs` (added before).
void write_image_files(const ImageOptions& o, const render::Image& image, io::OutputSet& outputs);

/// The scene (its density not yet made) and the lighting settings the options give, every flag
/// checked: what lbl-cloud runs on one rank or over several.
struct RunPlan {
    scene::Scene scene;
    scene::LightingSettings settings;
    scene::BackendKind backend = scene::BackendKind::cpu;
    bool auto_solver = true;  ///< --solver auto
    bool rendered = false;    ///< an image is asked for
};
RunPlan plan_run(Options& o);

/// Where lbl-cloud runs: one process, or each of several MPI ranks (cloud_mpi.cpp). The run
/// (cloud_run.cpp) is one for both; what differs between them is here.
class Processes {
public:
    virtual ~Processes() = default;
    [[nodiscard]] virtual int rank() const = 0;
    [[nodiscard]] virtual int ranks() const = 0;
    /// Runs `part` on every process; where it throws on one, every process throws its message
    /// (mpi::agree), and no process is left waiting for another.
    virtual void agree(const std::function<void()>& part) const = 0;
    /// The lattice's domain, made once its extents are known: the whole lattice, or this rank's block.
    virtual const Domain& make_domain(const Extents& extents) const = 0;
    /// This process's density over its block and two sites around it (Block::grown(2); in one
    /// process the whole lattice's), generated or read. `prepare` is called first, with the
    /// lattice's extents and the most the load holds for a block (it makes the domain and checks
    /// the memory).
    using Prepare = std::function<void(const Extents&, const std::function<double(const Block&)>& load_bytes)>;
    virtual DensityField<float> load_density(const VolumeOptions& o, std::string& source,
                                             const Prepare& prepare) const = 0;
    /// Refuses an image these processes cannot compose (over MPI ranks: more pixels than MPI counts).
    virtual void require_image(long long width, long long height) const = 0;
    /// `bytes` summed over the processes on this machine, and how many they are.
    [[nodiscard]] virtual std::pair<double, int> on_this_machine(double bytes) const = 0;
    /// The file this process writes its part of the light field to (one process: `path` itself).
    [[nodiscard]] virtual std::string part_file(const std::string& path) const = 0;
};
/// The processes of a run in one process, and over MPI ranks (where this build has MPI).
std::unique_ptr<Processes> one_process();
std::unique_ptr<Processes> mpi_ranks();
/// lbl-cloud's run: the scene, the lighting, the picture and the light field, the summary.
int run(Options o, const Processes& where);

/// The summary's lines on the medium: the scene's, the lattice's after truncation, its stability.
void print_medium(const scene::Scene& scene, const scene::Illumination& light);

/// The summary's residual line: the residual against the tolerance, and the error estimate where the
/// run measured one (a decay rate takes two falling residuals), else why there is none.
void print_residual(const scene::SteadyStateReport& report, double tolerance);

/// Where an address-space limit is set (ulimit -v), the summary's words on it: the limit and the
/// estimate against it, the run's `estimate` beside what was `mapped` at the check; else "".
std::string address_space(double mapped, double estimate);

/// The residual's history as --history writes it (a CSV line per residual check or sweep).
void write_history(const std::string& file, const scene::SteadyStateReport& report);


}  // namespace lbl::cloud
