#pragma once
/// A tiny built-in 5x7 bitmap font for labels on rendered images (ASCII 32–126), so the
/// renderer needs no font files.
#include <spacearm/render/scene.hpp>

#include <cstdint>
#include <string>

namespace spacearm::render::detail {

constexpr int kGlyphW = 5, kGlyphH = 7, kAdvance = 6;

/// Width in pixels of `text` at the given integer scale.
int textWidth(const std::string& text, int scale);
inline int textHeight(int scale) { return kGlyphH * scale; }
/// Draws `text` with its top-left corner at (x, y), blending `colour` over the image.
/// Characters outside ASCII 32–126 are drawn as '?'.
void drawText(Image& image, int x, int y, const std::string& text, std::uint32_t colour, int scale);
/// Fills a rectangle, blending `colour` (its alpha channel is the opacity).
void fillRect(Image& image, int x, int y, int w, int h, std::uint32_t colour);

}  // namespace spacearm::render::detail
