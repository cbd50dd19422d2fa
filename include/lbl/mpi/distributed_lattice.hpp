#pragma once
// A lattice stepped over MPI ranks: each rank steps its block (decomposition.hpp)
// with the CPU backend's own step, then copies into its neighbours' halos the
// populations that cross into them, so that every owned site is updated from
// the same values as on one rank, bit for bit.
//
// After a step a site's population f_i is what the next step pulls into the site
// at r + c_i: across the face towards a neighbour only the directions with c
// pointing at it cross (5 of D3Q19's 19, 9 of D3Q27's 27). The axes are
// exchanged one after the other, x, y, z, each plane spanning the halos of the
// axes before it: a population that crosses an edge or a corner reaches the
// diagonal neighbour in two or three hops, through the halos, and no message
// goes to a diagonal neighbour.
#include <mpi.h>

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <new>
#include <span>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "lbl/backend/cpu/stream_collide.hpp"
#include "lbl/core/decomposition.hpp"
#include "lbl/populations/population_lattice.hpp"

namespace lbl::mpi {

template <class T>
MPI_Datatype datatype() {
    if constexpr (std::is_same_v<T, float>) return MPI_FLOAT;
    else if constexpr (std::is_same_v<T, std::uint8_t>) return MPI_UINT8_T;
    else if constexpr (std::is_same_v<T, double>) return MPI_DOUBLE;
    else static_assert(sizeof(T) == 0, "fields exchanged as float, double or bytes");
}

/// Throws with the call's name where an MPI call failed (MPI_ERRORS_RETURN set on the communicator).
inline void require_success(int code, const char* call) {
    if (code == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(code, text, &length);
    throw std::runtime_error(std::string(call) + " failed: " + std::string(text, std::size_t(length)));
}

/// The rank's place in the grid of blocks: a Cartesian communicator over `comm`'s ranks.
class CartesianGrid {
public:
    CartesianGrid(MPI_Comm comm, const Extents& global, const Boundaries& boundaries,
                  std::array<int, 3> fixed_dims = {0, 0, 0}) {
        require_success(MPI_Comm_size(comm, &ranks_), "MPI_Comm_size");
        const auto dims = choose_dims(ranks_, global, boundaries, fixed_dims);
        // The communicator's dimensions are (z, y, x), so that consecutive ranks share x-rows' planes.
        const int cart_dims[3] = {dims[2], dims[1], dims[0]};
        const int periods[3] = {0, 0, 0};
        require_success(MPI_Cart_create(comm, 3, cart_dims, periods, 0, &comm_), "MPI_Cart_create");
        MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
        require_success(MPI_Comm_rank(comm_, &rank_), "MPI_Comm_rank");
        int at[3] = {0, 0, 0};
        require_success(MPI_Cart_coords(comm_, rank_, 3, at), "MPI_Cart_coords");
        block_ = Block(global, boundaries, dims, {at[2], at[1], at[0]});
        for (int a = 0; a < 3; ++a)
            require_success(
                MPI_Cart_shift(comm_, 2 - a, 1, &neighbour_[std::size_t(a)][0], &neighbour_[std::size_t(a)][1]),
                "MPI_Cart_shift");
    }
    CartesianGrid(const CartesianGrid&) = delete;
    CartesianGrid& operator=(const CartesianGrid&) = delete;
    ~CartesianGrid() {
        if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
    }

    [[nodiscard]] MPI_Comm comm() const { return comm_; }
    [[nodiscard]] int rank() const { return rank_; }
    [[nodiscard]] const Block& block() const { return block_; }
    [[nodiscard]] int ranks() const { return ranks_; }
    /// Another rank's block.
    [[nodiscard]] Block block_of(int rank) const {
        int at[3] = {0, 0, 0};
        require_success(MPI_Cart_coords(comm_, rank, 3, at), "MPI_Cart_coords");
        return Block(block_.global, block_.boundaries, block_.dims, {at[2], at[1], at[0]});
    }
    /// The rank across the low (0) or high (1) face along an axis, or MPI_PROC_NULL.
    [[nodiscard]] int neighbour(int axis, int side) const { return neighbour_[std::size_t(axis)][std::size_t(side)]; }

private:
    MPI_Comm comm_ = MPI_COMM_NULL;
    int rank_ = 0, ranks_ = 1;
    Block block_;
    std::array<std::array<int, 2>, 3> neighbour_{};
};

/// Each value summed over the ranks of `comm`, in place.
inline void sum_over_ranks(MPI_Comm comm, std::span<double> values) {
    require_success(MPI_Allreduce(MPI_IN_PLACE, values.data(), int(values.size()), MPI_DOUBLE, MPI_SUM, comm),
                    "MPI_Allreduce");
}

/// The largest of every rank's value.
template <class T>
T largest_over_ranks(MPI_Comm comm, T value) {
    require_success(MPI_Allreduce(MPI_IN_PLACE, &value, 1, datatype<T>(), MPI_MAX, comm), "MPI_Allreduce");
    return value;
}

/// The messages of one exchange, towards the low and the high face.
template <class T>
struct FaceBuffers {
    std::array<std::vector<T>, 2> sent, received;
};

/// One exchange over the faces of a rank's block, axis by axis (x, y, z): `pack(a, side, out)`
/// fills what goes to the neighbour across the face (side 0 low, 1 high), `unpack(a, side, in)`
/// takes what came from it. Each axis's planes span the halos of the axes before it, so values
/// reach edge and corner neighbours in two or three hops. Returns the bytes this rank sent.
template <class T, class Pack, class Unpack>
double exchange_faces(const CartesianGrid& grid, FaceBuffers<T>& buffers, Pack&& pack, Unpack&& unpack) {
    double bytes = 0.0;
    for (int a = 0; a < 3; ++a) {
        if (grid.block().dims[a] == 1) continue;
        MPI_Request requests[4];
        int count = 0;
        auto tag = [](int axis, int side) { return 2 * axis + side; };
        for (int side = 0; side < 2; ++side) {
            const int other = grid.neighbour(a, side);
            if (other == MPI_PROC_NULL) continue;
            auto& out = buffers.sent[std::size_t(side)];
            pack(a, side, out);
            auto& in = buffers.received[std::size_t(side)];
            in.resize(out.size());  // the neighbour's face has the same sites and directions
            require_success(MPI_Irecv(in.data(), int(in.size()), datatype<T>(), other, tag(a, 1 - side), grid.comm(),
                                      &requests[count++]),
                            "MPI_Irecv");
        }
        for (int side = 0; side < 2; ++side) {
            const int other = grid.neighbour(a, side);
            if (other == MPI_PROC_NULL) continue;
            auto& out = buffers.sent[std::size_t(side)];
            bytes += double(out.size() * sizeof(T));
            require_success(MPI_Isend(out.data(), int(out.size()), datatype<T>(), other, tag(a, side), grid.comm(),
                                      &requests[count++]),
                            "MPI_Isend");
        }
        require_success(MPI_Waitall(count, requests, MPI_STATUSES_IGNORE), "MPI_Waitall");
        for (int side = 0; side < 2; ++side)
            if (grid.neighbour(a, side) != MPI_PROC_NULL) unpack(a, side, buffers.received[std::size_t(side)]);
    }
    return bytes;
}

/// Fills the halos of a field over a rank's block grown by `width` (Block::grown; width 1: the
/// local lattice; `components` values per site, site-major) with the values its neighbours own
/// there. Each neighbour owns every site of the halo beside it, so blocks split along an axis must
/// be `width` sites thick at least.
template <class T>
double exchange_halo(const CartesianGrid& grid, std::span<T> field, int components, FaceBuffers<T>& buffers,
                     long long width = 1) {
    const Block& b = grid.block();
    const Extents e = b.grown(width).extents();
    const auto k = std::size_t(components);
    if (field.size() != e.sites() * k) throw std::invalid_argument("a halo exchange of a field of another size");
    for (int a = 0; a < 3; ++a)
        if (b.dims[a] > 1 && b.global[a] / b.dims[a] < width)
            throw std::invalid_argument("blocks of " + std::to_string(b.global[a] / b.dims[a]) + " site" +
                                        (b.global[a] / b.dims[a] == 1 ? "" : "s") + " along axis " +
                                        std::string(1, "xyz"[a]) + " are thinner than a halo of " +
                                        std::to_string(width) + ": fewer ranks, or a larger lattice");
    // Along a split axis the halo is `width` planes; the neighbour's are the owned planes beside it.
    auto for_each_in_slab = [&](int a, long long first, auto&& f) {
        for (long long plane = first; plane < first + width; ++plane) for_each_in_plane(e, a, plane, f);
    };
    return exchange_faces<T>(
        grid, buffers,
        [&](int a, int side, std::vector<T>& out) {
            out.clear();
            out.reserve(plane_sites(e, a) * std::size_t(width) * k);
            for_each_in_slab(a, side == 0 ? width : e[a] - 2 * width, [&](std::size_t s) {
                out.insert(out.end(), field.begin() + std::ptrdiff_t(s * k),
                           field.begin() + std::ptrdiff_t((s + 1) * k));
            });
        },
        [&](int a, int side, const std::vector<T>& in) {
            std::size_t n = 0;
            for_each_in_slab(a, side == 0 ? 0 : e[a] - width, [&](std::size_t s) {
                std::copy_n(in.begin() + std::ptrdiff_t(n), k, field.begin() + std::ptrdiff_t(s * k));
                n += k;
            });
        });
}

/// A two-buffer lattice of type Lat over the ranks of a CartesianGrid, its halos kept current.
template <class Lat>
class DistributedLattice {
    static_assert(!Lat::in_place, "in place, odd steps hold streamed values: the halo exchange needs two buffers");

public:
    using lattice_type = Lat;
    using D = typename Lat::descriptor;
    using T = typename Lat::value_type;
    static constexpr int q = D::q;

    DistributedLattice(MPI_Comm comm, const Extents& global, const Boundaries& boundaries,
                       std::array<int, 3> fixed_dims = {0, 0, 0})
        : grid_(comm, global, boundaries, fixed_dims),
          lattice_(grid_.block().local(), grid_.block().local_boundaries()),
          crossing_(crossing_directions(velocities3<D>)) {}

    [[nodiscard]] const CartesianGrid& grid() const { return grid_; }
    [[nodiscard]] const Block& block() const { return grid_.block(); }
    [[nodiscard]] Lat& lattice() { return lattice_; }
    [[nodiscard]] const Lat& lattice() const { return lattice_; }
    void set_inflow(int i, double value) { lattice_.set_inflow(i, value); }

    /// One step of every rank's block, then the halo exchange. `density` is the rank's part, on
    /// the local lattice's extents (halos included).
    template <class Exec = cpu::simd, class C, class Density = UniformDensity>
    void step(const C& collision, const Density& density = {}) {
        cpu::stream_collide<Exec>(lattice_, collision, density);
        exchange();
    }

    /// Copies into each neighbour's halo the populations that cross into it.
    void exchange() {
        const double start = MPI_Wtime();
        const Extents e = lattice_.extents();
        bytes_ += exchange_faces<T>(
            grid_, buffers_,
            [&](int a, int side, std::vector<T>& out) {
                const long long plane = side == 0 ? 1 : e[a] - 2;  // the owned sites next to the halo
                pack(a, plane, crossing_[std::size_t(a)][std::size_t(side)], out);
            },
            [&](int a, int side, const std::vector<T>& in) {
                // What arrives from the neighbour at `side` crosses towards the opposite side.
                const long long plane = side == 0 ? 0 : e[a] - 1;
                unpack(a, plane, crossing_[std::size_t(a)][std::size_t(1 - side)], in);
            });
        ++exchanges_;
        seconds_ += MPI_Wtime() - start;
    }

    /// A field of `components` values per site of the local lattice (site-major) given the
    /// neighbours' values in its halos: after it, every site reads as on one rank.
    void exchange_field(std::span<float> field, int components) {
        const double start = MPI_Wtime();
        exchange_halo(grid_, field, components, field_buffers_);
        seconds_ += MPI_Wtime() - start;
    }

    /// The local lattice's site of a global site this rank owns.
    [[nodiscard]] std::size_t local_site(long long x, long long y, long long z) const {
        return block().local_site(x, y, z);
    }
    /// Each value summed over the ranks, in place.
    void sum_over_ranks(std::span<double> values) const { mpi::sum_over_ranks(grid_.comm(), values); }
    /// Bytes this rank sent per exchange, on average; seconds spent exchanging in all.
    [[nodiscard]] double halo_bytes_per_step() const { return exchanges_ ? bytes_ / double(exchanges_) : 0.0; }
    [[nodiscard]] double communication_seconds() const { return seconds_; }

private:
    void pack(int a, long long plane, const std::vector<int>& directions, std::vector<T>& out) const {
        out.clear();
        out.reserve(directions.size() * plane_sites(lattice_.extents(), a));
        for (const int i : directions)
            for_each_in_plane(lattice_.extents(), a, plane, [&](std::size_t s) { out.push_back(lattice_(s, i)); });
    }
    void unpack(int a, long long plane, const std::vector<int>& directions, const std::vector<T>& in) {
        std::size_t k = 0;
        for (const int i : directions)
            for_each_in_plane(lattice_.extents(), a, plane, [&](std::size_t s) { lattice_(s, i) = in[k++]; });
    }

    CartesianGrid grid_;
    Lat lattice_;
    CrossingDirections crossing_;
    FaceBuffers<T> buffers_;
    FaceBuffers<float> field_buffers_;
    double bytes_ = 0.0, seconds_ = 0.0;
    long long exchanges_ = 0;
};

/// Time stepping over the ranks, as scene::iterate_to_steady_state drives it: the densities of
/// the sites this rank owns, its sums taken over all ranks (scene::DistributedStepper).
template <class Lat, class C, class Density = UniformDensity, class Exec = cpu::simd>
class DistributedLatticeStepper {
public:
    /// `lattice` and `density` (the rank's part, halos included) must outlive the stepper.
    DistributedLatticeStepper(DistributedLattice<Lat>& lattice, const C& collision, const Density& density = {})
        : lattice_(lattice), collision_(collision), density_(density) {}

    void advance(long long steps) {
        for (long long t = 0; t < steps; ++t) lattice_.template step<Exec>(collision_, density_);
    }
    void density(std::vector<float>& rho) const {
        lattice_.lattice().site_densities(local_);
        owned_part(lattice_.block(), local_, rho);
    }
    [[nodiscard]] std::size_t sites() const { return lattice_.block().owned_extents().sites(); }
    [[nodiscard]] Extents extents() const { return lattice_.block().owned_extents(); }
    [[nodiscard]] std::array<long long, 3> origin() const { return lattice_.block().begin; }
    void sum_over_ranks(std::span<double> values) const { lattice_.sum_over_ranks(values); }

private:
    DistributedLattice<Lat>& lattice_;
    C collision_;
    const Density& density_;
    mutable std::vector<float> local_;
};

/// What agree() throws: the same failure on every rank at once, which every rank may end with as
/// it would alone (a failure that is not, one rank's own, must end the others: MPI_Abort).
class AgreedInvalidArgument : public std::invalid_argument {
public:
    using std::invalid_argument::invalid_argument;
};
class AgreedFailure : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};
class AgreedOutOfMemory : public std::bad_alloc {};

/// Runs `part` on every rank of `comm`. Where it throws on any rank, every rank throws, with the
/// message of the lowest rank that failed: no rank is left waiting in a collective call for one
/// that has given up (a rank that cannot read its part of the input, say). Bad input
/// (std::invalid_argument) stays bad input on every rank: AgreedInvalidArgument; memory that ran
/// out, AgreedOutOfMemory; else AgreedFailure.
template <class F>
void agree(MPI_Comm comm, F&& part) {
    std::string message;
    int kind = 0;  // 0: none, 1: failed, 2: bad input, 3: out of memory
    try {
        part();
    } catch (const std::invalid_argument& e) {
        kind = 2;
        message = e.what();
    } catch (const std::bad_alloc&) {
        kind = 3;
    } catch (const std::exception& e) {
        kind = 1;
        message = e.what();
    }
    int rank = 0;
    MPI_Comm_rank(comm, &rank);
    const int mine = kind ? rank : std::numeric_limits<int>::max();
    int first = 0;
    require_success(MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm), "MPI_Allreduce");
    if (first == std::numeric_limits<int>::max()) return;
    int header[2] = {int(message.size()), kind};
    require_success(MPI_Bcast(header, 2, MPI_INT, first, comm), "MPI_Bcast");
    message.resize(std::size_t(header[0]));
    require_success(MPI_Bcast(message.data(), header[0], MPI_CHAR, first, comm), "MPI_Bcast");
    const std::string text = "rank " + std::to_string(first) + ": " + message;
    if (header[1] == 3) throw AgreedOutOfMemory();
    if (header[1] == 2) throw AgreedInvalidArgument(text);
    throw AgreedFailure(text);
}

}  // namespace lbl::mpi
