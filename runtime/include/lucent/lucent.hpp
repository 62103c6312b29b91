// lucent runtime: umbrella header.
//
// Include this one header to use the runtime. It is header-only, C++17 and
// needs nothing but the standard library. The LUT decoder and queries land
// with the format (issue #4); this release carries the version and the packed
// table index that every part of lucent shares.
#pragma once

#include "lucent/packed.hpp"
#include "lucent/version.hpp"
