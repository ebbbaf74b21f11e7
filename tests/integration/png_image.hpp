#pragma once
// Reads an 8-bit RGB or RGBA, non-interlaced PNG (what headless Chromium's screenshots
// are) into RGBA pixels, for the viewer test's pixel checks. zlib inflates; the five
// scanline filters are undone here.

#include <zlib.h>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace omni::testing {

struct Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgba;
  struct Pixel {
    int r, g, b;
  };
  Pixel at(int x, int y) const {
    const std::size_t i = 4 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x));
    return {rgba[i], rgba[i + 1], rgba[i + 2]};
  }
};

/// Empty error string on success.
inline std::string read_png(const std::string& path, Image* image) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  const std::string file = s.str();
  if (file.size() < 8 || file.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0) return "not a PNG";
  const auto be32 = [&](std::size_t at) {
    return static_cast<std::uint32_t>(static_cast<std::uint8_t>(file[at])) << 24 |
           static_cast<std::uint32_t>(static_cast<std::uint8_t>(file[at + 1])) << 16 |
           static_cast<std::uint32_t>(static_cast<std::uint8_t>(file[at + 2])) << 8 |
           static_cast<std::uint32_t>(static_cast<std::uint8_t>(file[at + 3]));
  };
  std::size_t at = 8;
  int channels = 0;
  std::string idat;
  while (at + 12 <= file.size()) {
    const std::uint32_t length = be32(at);
    const std::string type = file.substr(at + 4, 4);
    if (at + 12 + length > file.size()) return "truncated chunk";
    if (type == "IHDR") {
      image->width = static_cast<int>(be32(at + 8));
      image->height = static_cast<int>(be32(at + 12));
      const int depth = static_cast<std::uint8_t>(file[at + 16]);
      const int colour = static_cast<std::uint8_t>(file[at + 17]);
      const int interlace = static_cast<std::uint8_t>(file[at + 20]);
      if (depth != 8 || interlace != 0 || (colour != 2 && colour != 6)) return "unsupported PNG kind";
      channels = colour == 6 ? 4 : 3;
    } else if (type == "IDAT") {
      idat += file.substr(at + 8, length);
    } else if (type == "IEND") {
      break;
    }
    at += 12 + length;
  }
  if (channels == 0) return "no IHDR";
  const std::size_t stride = static_cast<std::size_t>(image->width) * static_cast<std::size_t>(channels);
  std::vector<std::uint8_t> raw((stride + 1) * static_cast<std::size_t>(image->height));
  uLongf size = static_cast<uLongf>(raw.size());
  if (uncompress(raw.data(), &size, reinterpret_cast<const Bytef*>(idat.data()), static_cast<uLong>(idat.size())) != Z_OK ||
      size != raw.size()) {
    return "IDAT does not inflate";
  }
  std::vector<std::uint8_t> pixels(stride * static_cast<std::size_t>(image->height));
  for (int y = 0; y < image->height; ++y) {
    const std::uint8_t filter = raw[static_cast<std::size_t>(y) * (stride + 1)];
    const std::uint8_t* line = &raw[static_cast<std::size_t>(y) * (stride + 1) + 1];
    std::uint8_t* out = &pixels[static_cast<std::size_t>(y) * stride];
    const std::uint8_t* up = y > 0 ? out - stride : nullptr;
    for (std::size_t x = 0; x < stride; ++x) {
      const int a = x >= static_cast<std::size_t>(channels) ? out[x - static_cast<std::size_t>(channels)] : 0;
      const int b = up != nullptr ? up[x] : 0;
      const int c = up != nullptr && x >= static_cast<std::size_t>(channels) ? up[x - static_cast<std::size_t>(channels)] : 0;
      int predictor = 0;
      switch (filter) {
        case 0: predictor = 0; break;
        case 1: predictor = a; break;
        case 2: predictor = b; break;
        case 3: predictor = (a + b) / 2; break;
        case 4: {
          const int p = a + b - c;
          const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          predictor = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
          break;
        }
        default: return "bad filter";
      }
      out[x] = static_cast<std::uint8_t>(line[x] + predictor);
    }
  }
  image->rgba.resize(4 * static_cast<std::size_t>(image->width) * static_cast<std::size_t>(image->height));
  for (std::size_t p = 0; p < static_cast<std::size_t>(image->width) * static_cast<std::size_t>(image->height); ++p) {
    for (int ch = 0; ch < 3; ++ch) image->rgba[4 * p + static_cast<std::size_t>(ch)] = pixels[p * static_cast<std::size_t>(channels) + static_cast<std::size_t>(ch)];
    image->rgba[4 * p + 3] = channels == 4 ? pixels[p * 4 + 3] : 255;
  }
  return "";
}

}  // namespace omni::testing
