#include <catch2/catch.hpp>

#include <random>

#include <lbl/collision/physical.hpp>

#include "helpers.hpp"

using namespace lbl;

namespace {

template <Descriptor D>
using Dense = std::array<std::array<double, D::q>, D::q>;

template <Descriptor D>
Dense<D> as_array(const Matrix<D>& m) {
    Dense<D> out{};
    for (int i = 0; i < D::q; ++i)
        for (int j = 0; j < D::q; ++j) out[i][j] = m(i, j);
    return out;
}

/// The product by the blocks against the plain sum over j >= first, in double and in float.
template <Descriptor D, int first>
void check_blocks_give_the_product(const Dense<D>& m, unsigned seed) {
    const collision::ReflectionBlocks<D, first> blocks(m);
    REQUIRE(blocks.exact());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int trial = 0; trial < 10; ++trial) {
        std::array<double, D::q> x{};
        std::array<float, D::q> xf{};
        for (int j = first; j < D::q; ++j) xf[j] = static_cast<float>(x[j] = u(rng));
        const auto y = blocks.apply(x);
        const auto yf = blocks.apply(xf);
        for (int i = first; i < D::q; ++i) {
            double expected = 0.0, scale = 0.0;
            for (int j = first; j < D::q; ++j) {
                expected += m[i][j] * x[j];
                scale += std::abs(m[i][j] * x[j]);
            }
            CHECK(std::abs(y[i] - expected) <= 1e-14 * scale + 1e-300);
            CHECK(std::abs(double(yf[i]) - expected) <= 2e-6 * scale);
        }
    }
}

}  // namespace

TEST_CASE("reflection blocks give the HG phase matrix's product on every descriptor", "[collision][blocks]") {
    for (const double g : {-0.5, 0.0, 0.3, 0.85, 0.95}) {
        CAPTURE(g);
        const phase::HenyeyGreenstein hg(g);
        check_blocks_give_the_product<D3Q19, 1>(as_array<D3Q19>(phase::ordinate_phase_matrix<D3Q19>(hg)), 1);
        check_blocks_give_the_product<D3Q27, 1>(as_array<D3Q27>(phase::ordinate_phase_matrix<D3Q27>(hg)), 2);
        // The seed's matrix keeps the rest direction: its orbit joins the even block.
        const Matrix<D3Q19> seed = seed_lambda<D3Q19>(ScatteringCoefficients{0.9, 0.1}, hg) - Matrix<D3Q19>::Identity();
        check_blocks_give_the_product<D3Q19, 0>(as_array<D3Q19>(seed), 3);
    }
    const Matrix<D1Q2> two_stream = collision::TwoStream<D1Q2>(0.3).lambda();
    check_blocks_give_the_product<D1Q2, 0>(as_array<D1Q2>(two_stream), 4);
}

TEST_CASE("reflection blocks of D3Q19 are 6, 3, 3, 3, 1, 1, 1 orbits wide", "[collision][blocks]") {
    // 36 + 3 * 9 + 3 multiplies in place of 18 * 18; with the rest orbit the even block is 7 wide.
    STATIC_REQUIRE(collision::ReflectionBlocks<D3Q19, 1>::multiplies() == 66);
    STATIC_REQUIRE(collision::ReflectionBlocks<D3Q19, 0>::multiplies() == 79);
    // D3Q27: the body diagonals add an orbit to every block but the odd-odd-odd one it alone carries.
    STATIC_REQUIRE(collision::ReflectionBlocks<D3Q27, 1>::multiplies() == 49 + 3 * 16 + 3 * 4 + 1);
}

TEST_CASE("a matrix that does not commute with the reflections keeps the dense product", "[collision][blocks]") {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    Dense<D3Q19> m{};
    for (auto& row : m)
        for (double& v : row) v = u(rng);
    CHECK_FALSE(collision::ReflectionBlocks<D3Q19, 1>(m).exact());
    // One entry off the symmetry is enough.
    Dense<D3Q19> nearly = as_array<D3Q19>(phase::ordinate_phase_matrix<D3Q19>(phase::HenyeyGreenstein(0.6)));
    nearly[1][7] += 1e-6;
    CHECK_FALSE(collision::ReflectionBlocks<D3Q19, 1>(nearly).exact());
    const collision::ScatteringProduct<D3Q19, false> product(nearly);
    CHECK_FALSE(product.blocked());
    std::array<double, 19> x{};
    for (int j = 1; j < 19; ++j) x[j] = u(rng);
    const auto y = product(x);
    for (int i = 1; i < 19; ++i) {
        double expected = 0.0;
        for (int j = 1; j < 19; ++j) expected += nearly[i][j] * x[j];
        CHECK(y[i] == Approx(expected).epsilon(1e-14).margin(1e-15));
    }
}

TEST_CASE("the anisotropic collisions run on the reflection blocks", "[collision][blocks]") {
    CHECK(collision::Physical<phase::HenyeyGreenstein, D3Q19>({0.9, 0.1, 1.0}, phase::HenyeyGreenstein(0.85)).blocked());
    CHECK(collision::Physical<phase::HenyeyGreenstein, D3Q27>({0.9, 0.1, 1.0}, phase::HenyeyGreenstein(-0.4)).blocked());
    CHECK(collision::SeedAnisotropic<D3Q19>({0.9, 0.1}, phase::HenyeyGreenstein(0.8)).blocked());
    CHECK(collision::SeedAnisotropic<D3Q19, phase::HenyeyGreenstein, collision::non_absorbing>(
              {0.9, 0.0}, phase::HenyeyGreenstein(0.8))
              .blocked());
}
