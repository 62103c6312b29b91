#include "lucent/baker/exr.hpp"

#include "lucent/baker/error.hpp"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <cstdio>
#include <set>

namespace lucent {

std::vector<std::string> exr_channel_names(const Lut& lut) {
    std::vector<std::string> names;
    std::set<std::string> used;
    for (uint32_t c = 0; c < lut.channel_count(); ++c) {
        std::string name(lut.channel_name(c));
        for (char& ch : name) {
            const bool keep = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                              ch == '_' || ch == '-';
            if (!keep) ch = '_';
        }
        if (name.empty()) name = "medium";
        std::string unique = name;
        for (int k = 2; used.count(unique); ++k) unique = name + "_" + std::to_string(k);
        used.insert(unique);
        names.push_back(unique);
    }
    return names;
}

namespace {

// Runs write(temp) and renames the temporary file over path, so a failed
// write never leaves a partial image. Error(Status::io) on failure.
template <class Write>
void write_through_temp(const std::string& path, Write&& write) {
    const std::string temp = path + ".tmp";
    try {
        write(temp);
    } catch (const std::exception& e) {
        std::remove(temp.c_str());
        throw Error(Status::io, "cannot write '" + path + "': " + e.what());
    }
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
        std::remove(temp.c_str());
        throw Error(Status::io, "cannot write '" + path + "'");
    }
}

}  // namespace

void write_lut_exr(const Lut& lut, const std::string& path) {
    const uint32_t m = lut.cell_count();
    const uint32_t channels = lut.channel_count();
    if (m == 0 || channels == 0) throw Error(Status::invalid_input, "the table is empty: no image to write");
    const std::vector<std::string> names = exr_channel_names(lut);
    write_through_temp(path, [&](const std::string& temp) {
        Imf::Header header{int(m), int(m)};
        header.compression() = Imf::ZIP_COMPRESSION;
        std::string original;
        for (uint32_t c = 0; c < channels; ++c) {
            header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
            original += (c ? "\n" : "") + std::string(lut.channel_name(c));
        }
        header.insert("lucentMedia", Imf::StringAttribute(original));
        header.insert("lucentUnits", Imf::StringAttribute("mesh units; pixel (x, y) = thickness of the chord between cells x and y"));
        Imf::OutputFile file(temp.c_str(), header);
        // One row buffer for all scanlines: a y stride of 0 maps every line to it.
        std::vector<float> row(size_t(m) * channels);
        Imf::FrameBuffer frame;
        for (uint32_t c = 0; c < channels; ++c)
            frame.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(row.data() + size_t(c) * m),
                                              sizeof(float), 0));
        file.setFrameBuffer(frame);
        for (uint32_t y = 0; y < m; ++y) {
            for (uint32_t c = 0; c < channels; ++c)
                for (uint32_t x = 0; x < m; ++x) row[size_t(c) * m + x] = float(lut.thickness(x, y, c));
            file.writePixels(1);
        }
    });
}

void write_rgb_exr(uint32_t width, uint32_t height, const std::vector<float>& rgb, const std::string& path) {
    if (width == 0 || height == 0 || rgb.size() != size_t(width) * height * 3)
        throw Error(Status::runtime, "write_rgb_exr: the pixels do not match the size");
    write_through_temp(path, [&](const std::string& temp) {
        Imf::Header header{int(width), int(height)};
        header.compression() = Imf::ZIP_COMPRESSION;
        Imf::FrameBuffer frame;
        const char* names[3] = {"R", "G", "B"};
        for (int c = 0; c < 3; ++c) {
            header.channels().insert(names[c], Imf::Channel(Imf::FLOAT));
            frame.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(rgb.data()) + c),
                                              3 * sizeof(float), 3 * sizeof(float) * width));
        }
        Imf::OutputFile file(temp.c_str(), header);
        file.setFrameBuffer(frame);
        file.writePixels(int(height));
    });
}

}  // namespace lucent
