// Uses lbl::openvdb as an installed package: reads the sample smoke.vdb, whose
// density grid's active box is (0,0,0)-(127,63,63) with values in [0, 1].
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>

#include <lbl/io/openvdb.hpp>

int main(int argc, char** argv) {
    if (argc != 2) {
        std::printf("usage: %s smoke.vdb\n", argv[0]);
        return 2;
    }
    if (!std::filesystem::exists(argv[1])) {
        std::printf("consumer openvdb skipped: %s not found\n", argv[1]);
        return 0;
    }
    try {
        const lbl::io::GridVolume v = lbl::io::read_vdb(argv[1]);
        const lbl::Extents& e = v.extents;
        if (e.nx != 128 || e.ny != 64 || e.nz != 64 || v.channels != 1 || v.values.size() != e.sites()) {
            std::printf("consumer openvdb: %lld x %lld x %lld voxels, %d channel(s); expected 128 x 64 x 64, 1\n", e.nx,
                        e.ny, e.nz, v.channels);
            return 1;
        }
        const auto [lo, hi] = std::minmax_element(v.values.begin(), v.values.end());
        if (*lo < 0.0f || *hi > 1.0f || *hi <= 0.0f) {
            std::printf("consumer openvdb: values in [%g, %g], expected within [0, 1] and not all 0\n", *lo, *hi);
            return 1;
        }
        std::printf("consumer openvdb ok: %lld x %lld x %lld voxels, values in [%g, %g]\n", e.nx, e.ny, e.nz, *lo, *hi);
        return 0;
    } catch (const std::exception& e) {
        std::printf("consumer openvdb: %s\n", e.what());
        return 1;
    }
}
