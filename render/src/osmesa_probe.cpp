// OSMesa core-profile probe.  libOSMesa exports the gl* entry points itself:
// link OSMesa alone (never libGL as well) and use GL_GLEXT_PROTOTYPES.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES
#endif
#include <GL/osmesa.h>  // pulls in <GL/gl.h>

#include "ale/render/osmesa_probe.hpp"

#include <stdexcept>
#include <string>
#include <vector>

namespace ale::render {
namespace {

// RAII so the context is released on every path, including exceptions.
struct ContextGuard {
    OSMesaContext ctx = nullptr;
    ~ContextGuard() {
        if (ctx) OSMesaDestroyContext(ctx);
    }
};

std::string GlString(GLenum name, const char* label) {
    const GLubyte* s = glGetString(name);
    if (!s) {
        throw std::runtime_error(std::string("ale::render::ProbeOsmesa: glGetString(") + label +
                                 ") returned null (glGetError=" + std::to_string(glGetError()) + ")");
    }
    return reinterpret_cast<const char*>(s);
}

}  // namespace

std::string ProbeOsmesa() {
    constexpr int kWidth = 16;
    constexpr int kHeight = 16;
    const int attribs[] = {
        OSMESA_FORMAT,                OSMESA_RGBA,
        OSMESA_DEPTH_BITS,            24,
        OSMESA_STENCIL_BITS,          0,
        OSMESA_ACCUM_BITS,            0,
        OSMESA_PROFILE,               OSMESA_CORE_PROFILE,
        OSMESA_CONTEXT_MAJOR_VERSION, 3,
        OSMESA_CONTEXT_MINOR_VERSION, 3,
        0};

    ContextGuard guard;
    guard.ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!guard.ctx) {
        throw std::runtime_error(
            "ale::render::ProbeOsmesa: OSMesaCreateContextAttribs failed to create an OpenGL 3.3 "
            "core-profile context (is libosmesa6 installed? try GALLIUM_DRIVER=llvmpipe)");
    }

    std::vector<GLubyte> buffer(static_cast<size_t>(kWidth) * kHeight * 4, 0);
    if (!OSMesaMakeCurrent(guard.ctx, buffer.data(), GL_UNSIGNED_BYTE, kWidth, kHeight)) {
        throw std::runtime_error("ale::render::ProbeOsmesa: OSMesaMakeCurrent failed on a " +
                                 std::to_string(kWidth) + "x" + std::to_string(kHeight) +
                                 " RGBA buffer");
    }

    std::string result = GlString(GL_RENDERER, "GL_RENDERER") + " | " + GlString(GL_VERSION, "GL_VERSION");

    // Touch the framebuffer once so a silently dead GL (e.g. libGL linked in
    // front of OSMesa) is detected, not just a context that exists.
    glClearColor(1.0f, 0.0f, 0.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glFinish();
    if (buffer[0] != 255 || buffer[3] != 255) {
        throw std::runtime_error(
            "ale::render::ProbeOsmesa: glClear did not reach the OSMesa buffer (GL calls are not "
            "going to OSMesa; is libGL linked as well?)");
    }
    return result;
}

}  // namespace ale::render
