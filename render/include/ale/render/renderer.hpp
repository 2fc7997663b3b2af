// OSMesa (core profile, llvmpipe) renderer of a Snapshot into an RGBA image, and PNG output.
// Headless: no display, no libGL (render-notes: linking libGL silences every GL call).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "ale/render/camera.hpp"
#include "ale/render/snapshot.hpp"

namespace ale::render {

/// 8-bit RGBA, rows from the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgba;
  const std::uint8_t* pixel(int x, int y) const { return &rgba[4 * (static_cast<std::size_t>(y) * width + x)]; }
};

/// Writes an 8-bit RGB PNG (alpha dropped); zlib level 1 (render-notes: 30–50 ms at 1280×720
/// against 75–80 ms at level 6). Throws std::runtime_error naming the path on failure.
void WritePng(const std::string& path, const Image& img, int compression_level = 1);

class Renderer {
 public:
  /// Creates the OSMesa core-profile context (one per renderer) and its buffers; throws
  /// std::runtime_error if OSMesa cannot give an OpenGL 3.3 core context. `samples` > 1:
  /// anti-aliasing by multisampling with that many samples per pixel (clamped to what the
  /// driver offers: llvmpipe has 4; samples() tells), 1: none.
  Renderer(int width, int height, int samples = 4);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  int width() const;
  int height() const;
  int samples() const;  ///< samples per pixel in use (1: no anti-aliasing)
  /// Draws the snapshot (depth test, headlight Lambert lighting, element edges, floor grid with
  /// its scale bar, time stamp, caption, colour bar, labels) and returns the image.
  const Image& Render(const Snapshot& s, const ViewCamera& camera);

  /// OSMesa contexts created by this process so far (a run without --render must keep it 0).
  static long ContextsCreated();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ale::render
