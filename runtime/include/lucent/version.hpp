// lucent runtime: library version.
//
// This is the version of the lucent library and tools. The LUT file format has
// its own version (format/SPEC.md); readers branch on that one, not on this.
// CMake reads the project version from these three lines.
#pragma once

#define LUCENT_VERSION_MAJOR 0
#define LUCENT_VERSION_MINOR 1
#define LUCENT_VERSION_PATCH 0

#define LUCENT_VERSION_STRING_(a, b, c) #a "." #b "." #c
#define LUCENT_VERSION_STRING_X_(a, b, c) LUCENT_VERSION_STRING_(a, b, c)
#define LUCENT_VERSION_STRING \
    LUCENT_VERSION_STRING_X_(LUCENT_VERSION_MAJOR, LUCENT_VERSION_MINOR, LUCENT_VERSION_PATCH)
