// The packed upper-triangle index shared by the format and the shaders.
#include <catch2/catch.hpp>

#include "lucent/packed.hpp"

#include <vector>

TEST_CASE("packed_index is a symmetric bijection onto 0 .. M(M+1)/2 - 1", "[runtime]") {
    for (uint32_t m : {1u, 2u, 3u, 17u, 64u}) {
        std::vector<int> seen(size_t(lucent::packed_count(m)), 0);
        for (uint32_t j = 0; j < m; ++j)
            for (uint32_t i = 0; i <= j; ++i) {
                const uint64_t k = lucent::packed_index(i, j);
                REQUIRE(k < seen.size());
                ++seen[size_t(k)];
                CHECK(lucent::packed_index(j, i) == k);
            }
        for (int s : seen) CHECK(s == 1);
    }
}

TEST_CASE("packed index math does not overflow at the largest tables", "[runtime][extremes]") {
    // M = 65535 is the format's limit; its table has more than 2^31 entries.
    CHECK(lucent::packed_count(65535) == 2147450880ull);
    CHECK(lucent::packed_index(65534, 65534) == 2147450879ull);
    CHECK(lucent::packed_index(0, 65534) == 2147385345ull);
    // Far past the format's limit the arithmetic is still exact.
    const uint64_t big = 4294967295ull;  // 2^32 - 1
    CHECK(lucent::packed_count(big) == (big / 2 + 1) * big);
    CHECK(lucent::packed_index(4294967294u, 4294967294u) == lucent::packed_count(4294967295ull) - 1);
    static_assert(lucent::packed_index(1, 1) == 2, "usable in constant expressions");
}
