// Fuzzes the Mitsuba .vol reader: any bytes either read as a volume whose sizes agree with its
// header, or are refused with the reader's std::runtime_error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

#include <lbl/io/mitsuba_vol.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    lbl::io::GridVolume volume;
    try {
        volume = lbl::io::read_mitsuba_vol(in, size, "input.vol");
    } catch (const std::runtime_error&) {
        return 0;  // refused by name: the expected outcome for bad bytes
    }
    // A volume that was read must be what its header says, with every value in the file. The
    // product in double cannot wrap as an integer one would, and is exact for what fits in an input.
    const auto& e = volume.extents;
    const double expected = double(e.nx) * double(e.ny) * double(e.nz) * double(volume.channels);
    if (e.nx <= 0 || e.ny <= 0 || e.nz <= 0 || volume.channels <= 0 || double(volume.values.size()) != expected ||
        48.0 + 4.0 * expected != double(size))
        std::abort();
    for (int a = 0; a < 3; ++a)
        if (!(volume.bounds[std::size_t(a)] < volume.bounds[std::size_t(a + 3)])) std::abort();
    return 0;
}
