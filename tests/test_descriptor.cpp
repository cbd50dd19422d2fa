#include <catch2/catch.hpp>

#include <lbl/lattice.hpp>

using namespace lbl;

namespace {
// Broken velocity sets the concept must reject.
struct WrongOpposite {
    static constexpr std::string_view name = "wrong-opposite";
    static constexpr int d = 1, q = 2;
    static constexpr std::array<std::array<int, 1>, 2> c{{{+1}, {-1}}};
    static constexpr std::array<int, 2> opposite{0, 1};
    static constexpr std::array<double, 2> weight{0.5, 0.5};
};
struct WeightsNotNormalised {
    static constexpr std::string_view name = "weights";
    static constexpr int d = 1, q = 2;
    static constexpr std::array<std::array<int, 1>, 2> c{{{+1}, {-1}}};
    static constexpr std::array<int, 2> opposite{1, 0};
    static constexpr std::array<double, 2> weight{0.5, 0.4};
};
struct OppositesNotAdjacent {
    static constexpr std::string_view name = "not-adjacent";
    static constexpr int d = 2, q = 4;
    static constexpr std::array<std::array<int, 2>, 4> c{{{+1, 0}, {0, +1}, {-1, 0}, {0, -1}}};
    static constexpr std::array<int, 4> opposite{2, 3, 0, 1};
    static constexpr std::array<double, 4> weight{0.25, 0.25, 0.25, 0.25};
};
}  // namespace

TEST_CASE("descriptor concept accepts the shipped sets and rejects broken ones", "[descriptor]") {
    STATIC_REQUIRE(Descriptor<D1Q2>);
    STATIC_REQUIRE(Descriptor<D3Q19>);
    STATIC_REQUIRE_FALSE(Descriptor<WrongOpposite>);
    STATIC_REQUIRE_FALSE(Descriptor<WeightsNotNormalised>);
    STATIC_REQUIRE_FALSE(Descriptor<OppositesNotAdjacent>);
    STATIC_REQUIRE_FALSE(Descriptor<int>);
}

TEST_CASE("D3Q19 tables follow the seed", "[descriptor]") {
    STATIC_REQUIRE(D3Q19::d == 3);
    STATIC_REQUIRE(D3Q19::q == 19);
    STATIC_REQUIRE(has_rest<D3Q19>);
    int axial = 0, diagonal = 0;
    double weights = 0.0;
    for (int i = 0; i < 19; ++i) {
        const int o = D3Q19::opposite[i];
        for (int a = 0; a < 3; ++a) CHECK(D3Q19::c[o][a] == -D3Q19::c[i][a]);
        if (i > 0) CHECK(o == (i % 2 == 1 ? i + 1 : i - 1));
        switch (direction_class<D3Q19>[i]) {
            case DirectionClass::rest:
                CHECK(i == 0);
                CHECK(speed<D3Q19>[i] == 0.0);
                break;
            case DirectionClass::axial:
                ++axial;
                CHECK(i <= 6);
                CHECK(D3Q19::weight[i] == 1.0 / 12.0);
                CHECK(speed<D3Q19>[i] == 1.0);
                break;
            case DirectionClass::diagonal:
                ++diagonal;
                CHECK(i >= 7);
                CHECK(D3Q19::weight[i] == 1.0 / 24.0);
                CHECK(speed<D3Q19>[i] == Approx(std::sqrt(2.0)).epsilon(1e-15));
                break;
            case DirectionClass::body_diagonal: FAIL("D3Q19 has no corners"); break;
        }
        weights += D3Q19::weight[i];
    }
    CHECK(axial == 6);
    CHECK(diagonal == 12);
    CHECK(weights == Approx(1.0).epsilon(1e-15));
}

TEST_CASE("D1Q2 is the two-stream set without rest", "[descriptor]") {
    STATIC_REQUIRE_FALSE(has_rest<D1Q2>);
    STATIC_REQUIRE(D1Q2::c[0][0] == 1);
    STATIC_REQUIRE(D1Q2::c[1][0] == -1);
    STATIC_REQUIRE(D1Q2::opposite[0] == 1);
    STATIC_REQUIRE(direction_class<D1Q2>[0] == DirectionClass::axial);
}

TEST_CASE("unit directions and cosines", "[descriptor]") {
    CHECK(cosine<D3Q19>(1, 2) == Approx(-1.0));
    CHECK(cosine<D3Q19>(1, 7) == Approx(std::sqrt(0.5)));
    CHECK(cosine<D3Q19>(7, 8) == Approx(-1.0));
    CHECK(cosine<D3Q19>(7, 9) == Approx(0.0).margin(1e-15));
    for (int i = 1; i < 19; ++i) CHECK(cosine<D3Q19>(i, i) == Approx(1.0).epsilon(1e-15));
}
