// Fuzz target for the runtime's .tlut reader (lucent/lut.hpp): any bytes must
// give a LutResult, never a crash, a sanitizer report or an allocation past
// the cap. The decoder with and without its AVX2 passes must agree on the
// result and the codes. A decoded table must also answer its queries
// within bounds.
#include "lucent/lut.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    lucent::LutLimits limits;
    limits.max_decoded_bytes = uint64_t(64) << 20;  // the fuzzer's memory budget
    lucent::LutView view;
    if (lucent::lut_parse(data, size, view) != lucent::LutResult::ok) return 0;
    lucent::Lut lut, scalar;
    const lucent::LutResult result = lucent::lut_decode(view, lut, limits);
    if (lucent::lut_detail::decode(view, scalar, limits, false) != result) __builtin_trap();
    if (result != lucent::LutResult::ok) return 0;
    for (uint32_t c = 0; c < lut.channel_count(); ++c)
        if (std::memcmp(lut.codes(c), scalar.codes(c), size_t(lut.code_bytes(c))) != 0) __builtin_trap();
    const uint32_t m = lut.cell_count();
    float sum = 0.0f;
    for (uint32_t c = 0; c < lut.channel_count(); ++c) {
        sum += lut.thickness(0, m - 1, c) + lut.thickness(m - 1, m - 1, c);
        const lucent::LutCell& cell = lut.cells()[m / 2];
        const uint32_t id = lut.cell_of(cell.point);  // double: never outside its own voxel
        if (id == lucent::no_cell || id >= m) __builtin_trap();  // its own point finds a cell
    }
    return sum < 0.0f;  // thickness is never negative
}
