// lucent baker, a writer: the thickness table as an OpenEXR image.
//
// The paper shows its table as a greyscale picture (its Fig. 8). This is
// the same picture in real units, for inspection in any EXR viewer: pixel
// (x, y) of channel c holds thickness(x, y, c) in mesh units as float32,
// for the full symmetric M x M table, one channel per medium.
#pragma once

#include "lucent/lut.hpp"

#include <string>
#include <vector>

namespace lucent {

// The channel names written for the LUT's channels: each name with
// characters other than letters, digits, '_' and '-' replaced by '_' (a
// '.' would make viewers read it as a layer), made unique by a suffix.
std::vector<std::string> exr_channel_names(const Lut& lut);

// Writes the image, scanline by scanline (memory O(M)), ZIP compressed,
// through a temporary file renamed over `path`. Throws Error(Status::io)
// when the file cannot be written.
void write_lut_exr(const Lut& lut, const std::string& path);

// An RGB float32 image (row 0 at the top, rgb interleaved), ZIP
// compressed, through a temporary file. Throws Error(Status::io).
void write_rgb_exr(uint32_t width, uint32_t height, const std::vector<float>& rgb, const std::string& path);

}  // namespace lucent
