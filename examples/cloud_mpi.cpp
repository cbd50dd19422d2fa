// lbl-cloud over MPI ranks (mpirun -np N lbl-cloud ...): what differs from one
// process (cloud_run.cpp runs the same run on every rank). The lattice is split
// in blocks, one a rank (mpi::RankDomain); each rank makes its block of the
// density and the two sites around it, generating it or reading only the voxels
// of a file that it reads; rank 0 composites the image and writes it and the
// summary; every rank writes its block of the light field as a .vdb file of its
// own. A rank that fails ends every rank with its message.
#include <mpi.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <lbl/mpi/rank_domain.hpp>
#include <lbl/scene/cloud_generator.hpp>

#include "cloud_parts.hpp"

namespace lbl::cloud {

namespace {

class MpiRanks final : public Processes {
public:
    MpiRanks() {
        MPI_Comm_rank(world_, &rank_);
        MPI_Comm_size(world_, &ranks_);
    }
    ~MpiRanks() override {
        if (node_ != MPI_COMM_NULL) MPI_Comm_free(&node_);
    }

    [[nodiscard]] int rank() const override { return rank_; }
    [[nodiscard]] int ranks() const override { return ranks_; }
    void agree(const std::function<void()>& part) const override { mpi::agree(world_, part); }
    const Domain& make_domain(const Extents& extents) const override {
        domain_.reset();
        grid_.emplace(world_, extents, Boundaries::open());
        domain_.emplace(*grid_);
        return *domain_;
    }

    /// No rank holds the whole density: a generated cloud is made block by block, each rank its
    /// own (scene::generate_cloud_part), and each rank reads the voxels of a file that its block reads.
    /// Every rank learns the lattice's extents first (from rank 0's read of the file's header), so
    /// that the memory is checked before the density is made.
    DensityField<float> load_density(const VolumeOptions& o, std::string& source,
                                     const Prepare& prepare) const override {
        const bool generated = o.input.empty();
        VolumeFile file;
        long long extents[3] = {o.size, o.size, o.size};
        if (generated) {
            source = generated_cloud_name(o.seed);
        } else {
            agree([&] {
                if (rank_ == 0) file = read_volume_file(o);
            });
            long long header[9] = {file.extents.nx, file.extents.ny, file.extents.nz};
            for (int k = 0; k < 6; ++k) header[3 + k] = file.vdb_box[std::size_t(k)];
            mpi::require_success(MPI_Bcast(header, 9, MPI_LONG_LONG, 0, world_), "MPI_Bcast");
            file.extents = Extents{header[0], header[1], header[2]};
            for (int k = 0; k < 6; ++k) file.vdb_box[std::size_t(k)] = std::int32_t(header[3 + k]);
            agree([&] {
                const Extents lattice = lattice_extents(o, file);
                extents[0] = lattice.nx, extents[1] = lattice.ny, extents[2] = lattice.nz;
                source = file_source(o, file);
            });
        }
        const Extents e{extents[0], extents[1], extents[2]};
        // Before the lighting, a generated cloud's automaton on the rank's block and its halo, or
        // the rank's part of a file.
        const scene::CloudParameters cloud = scene::cumulus(e, o.seed);
        prepare(e, [&](const Block& b) {
            return generated ? scene::generator_bytes(cloud, b.owned_region(), 2)
                             : density_part_bytes(o, file, b.grown(2));
        });
        const Block& block = grid_->block();
        std::vector<float> values;
        if (generated) {
            agree([&] { values = scene::generate_cloud_part(cloud, *domain_, 2); });
        } else {
            DensityFilePart part;
            agree([&] { part = read_density_part(o, file, block.grown(2)); });
            // --normalize divides by the whole's largest value.
            const float largest = mpi::largest_over_ranks(world_, part.largest);
            agree([&] { values = density_from_part(o, file, block.grown(2), std::move(part), largest); });
        }
        return DensityField<float>(block.grown(2).extents(), std::move(values));
    }

    [[nodiscard]] std::pair<double, int> on_this_machine(double bytes) const override {
        if (node_ == MPI_COMM_NULL)
            mpi::require_success(MPI_Comm_split_type(world_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node_),
                                 "MPI_Comm_split_type");
        double sum = 0.0;
        mpi::require_success(MPI_Allreduce(&bytes, &sum, 1, MPI_DOUBLE, MPI_SUM, node_), "MPI_Allreduce");
        int count = 1;
        MPI_Comm_size(node_, &count);
        return {sum, count};
    }
    void require_image(long long width, long long height) const override {
        mpi::require_pixels_over_ranks(width, height);
    }
    /// light.vdb as light.rank3.vdb.
    [[nodiscard]] std::string part_file(const std::string& path) const override {
        std::filesystem::path p(path);
        const std::string stem = p.stem().string() + ".rank" + std::to_string(rank_);
        return (p.parent_path() / (stem + p.extension().string())).string();
    }

private:
    MPI_Comm world_ = MPI_COMM_WORLD;
    int rank_ = 0, ranks_ = 1;
    mutable MPI_Comm node_ = MPI_COMM_NULL;
    mutable std::optional<mpi::CartesianGrid> grid_;
    mutable std::optional<mpi::RankDomain> domain_;
};

}  // namespace

std::unique_ptr<Processes> mpi_ranks() { return std::make_unique<MpiRanks>(); }

int run_over_ranks(Options o) { return run(std::move(o), *mpi_ranks()); }

}  // namespace lbl::cloud
