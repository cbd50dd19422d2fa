#pragma once
// Where a lattice's sites live: the whole lattice in one process, or one block of
// a lattice split over processes (MPI ranks: lbl/mpi/rank_domain.hpp). The lighting,
// the sun's march, the generated cloud and the renderer run the same code on
// either; what joins the blocks goes through here: their geometry
// (decomposition.hpp) and the collective operations over them. One process is
// the case of one part, where every collective is the identity and a block has
// no halo.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "lbl/core/decomposition.hpp"
#include "lbl/core/extents.hpp"

namespace lbl {

class Domain {
public:
    virtual ~Domain() = default;

    /// The number of parts, and this process's (0 .. parts() - 1).
    [[nodiscard]] virtual int parts() const = 0;
    [[nodiscard]] virtual int part() const = 0;
    /// This process's block of the lattice, and another part's.
    [[nodiscard]] virtual const Block& block() const = 0;
    [[nodiscard]] virtual Block block_of(int part) const = 0;

    /// Each value summed over the parts, in place, on every part.
    virtual void sum(std::span<double> values) const = 0;
    /// The largest of every part's value.
    [[nodiscard]] virtual double largest(double value) const = 0;
    /// Every part's `values` summed into `total` on part `to` (`total` is left alone on the others).
    virtual void sum_into(int to, std::span<const double> values, std::span<double> total) const = 0;
    /// Part `from`'s `bytes`, given to every part.
    virtual void broadcast(int from, std::span<unsigned char> bytes) const = 0;
    /// Every part's `mine`, in part order, into `all` (parts() times its size) on every part.
    virtual void gather(std::span<const double> mine, std::span<double> all) const = 0;

    /// Fills the halo of a field over this block grown by `width` (Block::grown; width 1: the local
    /// lattice), `components` values per site, with the values the neighbouring parts own there.
    virtual void fill_halo(std::span<float> field, int components, long long width = 1) const = 0;
    virtual void fill_halo(std::span<std::uint8_t> field, int components, long long width = 1) const = 0;

    /// One exchange over the block's faces with the neighbouring parts, axis by axis (x, y, z):
    /// `pack(axis, side, out)` fills what goes across the face (side 0 low, 1 high), `unpack(axis,
    /// side, in)` takes what came from there. Returns the bytes sent.
    using Pack = std::function<void(int axis, int side, std::vector<float>& out)>;
    using Unpack = std::function<void(int axis, int side, const std::vector<float>& in)>;
    virtual double exchange_faces(const Pack& pack, const Unpack& unpack) const = 0;

    /// Whether this process holds the whole lattice (one part).
    [[nodiscard]] bool whole() const { return parts() == 1; }
    /// The sum of one value over the parts.
    [[nodiscard]] double sum(double value) const {
        sum(std::span<double>(&value, 1));
        return value;
    }
};

/// The whole lattice in one process: one part, no halos, every collective the identity.
class OneProcess final : public Domain {
public:
    explicit OneProcess(const Extents& extents, const Boundaries& boundaries = Boundaries::open())
        : block_(extents, boundaries, {1, 1, 1}, {0, 0, 0}) {}

    [[nodiscard]] int parts() const override { return 1; }
    [[nodiscard]] int part() const override { return 0; }
    [[nodiscard]] const Block& block() const override { return block_; }
    [[nodiscard]] Block block_of(int part) const override {
        require_part(part);
        return block_;
    }
    void sum(std::span<double>) const override {}
    [[nodiscard]] double largest(double value) const override { return value; }
    void sum_into(int to, std::span<const double> values, std::span<double> total) const override {
        require_part(to);
        require_size(values.size(), total.size());
        std::copy(values.begin(), values.end(), total.begin());
    }
    void broadcast(int from, std::span<unsigned char>) const override { require_part(from); }
    void gather(std::span<const double> mine, std::span<double> all) const override {
        require_size(mine.size(), all.size());
        std::copy(mine.begin(), mine.end(), all.begin());
    }
    void fill_halo(std::span<float> field, int components, long long) const override {
        require_size(field.size(), block_.global.sites() * std::size_t(components));
    }
    void fill_halo(std::span<std::uint8_t> field, int components, long long) const override {
        require_size(field.size(), block_.global.sites() * std::size_t(components));
    }
    double exchange_faces(const Pack&, const Unpack&) const override { return 0.0; }

private:
    static void require_part(int part) {
        if (part != 0) throw std::invalid_argument("one process holds part 0 alone, not part " + std::to_string(part));
    }
    static void require_size(std::size_t a, std::size_t b) {
        if (a != b) throw std::invalid_argument("a collective over one process of fields of two sizes");
    }
    Block block_;
};

/// A part's owned values of a field (its owned extents' order) on its local lattice
/// (Block::local()), the halos filled from the neighbouring parts; in one process, as they are.
inline std::vector<float> on_local_lattice(const Domain& domain, std::vector<float> owned) {
    if (domain.whole()) return owned;
    const Block& b = domain.block();
    const Extents l = b.local(), o = b.owned_extents();
    if (owned.size() != o.sites()) throw std::invalid_argument("a part's field of another size than its block");
    std::vector<float> field(l.sites(), 0.0f);
    for (long long z = 0; z < o.nz; ++z)
        for (long long y = 0; y < o.ny; ++y)
            for (long long x = 0; x < o.nx; ++x)
                field[b.local_site(x + b.begin[0], y + b.begin[1], z + b.begin[2])] = owned[o.site(x, y, z)];
    domain.fill_halo(std::span<float>(field), 1);
    return field;
}

}  // namespace lbl
