// Fuzz target for one input format (LUCENT_FUZZ_FORMAT, e.g. "glb"): any bytes
// must load or fail with lucent::Error; anything else is a finding.
#include "lucent/baker/error.hpp"
#include "lucent/baker/load.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    try {
        lucent::load_scene_from_memory(data, size, LUCENT_FUZZ_FORMAT);
    } catch (const lucent::Error&) {
    }
    return 0;
}
