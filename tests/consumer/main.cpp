// Uses the installed runtime: the version and the packed-table index.
#include <lucent/lucent.hpp>

#include <cstdio>

int main() {
    static_assert(lucent::packed_index(2, 1) == 4, "k = j(j+1)/2 + i");
    const bool ok = lucent::packed_count(65535) == 2147450880ull;
    std::printf("lucent %s runtime: %s\n", LUCENT_VERSION_STRING, ok ? "ok" : "WRONG");
    return ok ? 0 : 1;
}
