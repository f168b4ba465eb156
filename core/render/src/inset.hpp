#pragma once
/// A zoomed inset of the reference path drawn into a corner of a scene image, so the
/// tracking is visible even when the whole satellite is in view.
#include <spacearm/render/scene.hpp>

#include <optional>

namespace spacearm::render::detail {

/// The view of the inset: the reference path's bounding box with a margin; nullopt when
/// there is no path, or the path already fills a good part of the main view.
std::optional<View> insetView(const SceneContent& content, const View& main, int main_w, int inset_w, int inset_h);
/// Copies `inset` into `image` at its bottom-right corner with a thin frame.
void pasteInset(Image& image, const Image& inset);

}  // namespace spacearm::render::detail
