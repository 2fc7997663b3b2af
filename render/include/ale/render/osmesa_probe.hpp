#pragma once
// Headless OpenGL availability check (OSMesa, no display needed).
#include <string>

namespace ale::render {

/// Creates an OSMesa OpenGL core-profile (>= 3.3) context, makes it current on
/// a small RGBA buffer, and returns "<GL_RENDERER> | <GL_VERSION>"
/// (e.g. "llvmpipe (LLVM 15.0.6, 256 bits) | 4.5 (Core Profile) Mesa 22.3.6").
/// The context is destroyed before returning.
/// Throws std::runtime_error with a descriptive message on failure.
std::string ProbeOsmesa();

}  // namespace ale::render
