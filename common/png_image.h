// png_image.h — writes 8-bit RGB images (height×width×3, top row first) as PNG files via libpng,
// and tiles many frames into one contact sheet. Never holds state; throws std::runtime_error on I/O errors.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace rcac {

// rgb: height*width*3 bytes, interleaved, top row first.
void write_png_rgb(const std::string& path, std::span<const uint8_t> rgb, int width, int height);

// Converts one channels-first frame (3×H×W, as environments hand them out) to interleaved H×W×3.
std::vector<uint8_t> chw_to_hwc(std::span<const uint8_t> chw, int width, int height);

// Tiles frames (each H×W×3 interleaved) into a grid `columns` wide with a `gap`-pixel dark border.
std::vector<uint8_t> contact_sheet(const std::vector<std::vector<uint8_t>>& frames, int width, int height,
                                   int columns, int gap, int* sheet_width, int* sheet_height);

}  // namespace rcac
