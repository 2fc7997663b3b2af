// OSMesa core-profile renderer. libOSMesa exports the gl* entry points itself: link it alone
// (never libGL as well) and use GL_GLEXT_PROTOTYPES.
#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES
#endif
#include <GL/osmesa.h>  // pulls in <GL/gl.h>
#include <GL/glext.h>
#include <png.h>
#include <stb/stb_easy_font.h>

#include "ale/render/colormap.hpp"
#include "ale/render/renderer.hpp"
#include "ale/render/scale.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace ale::render {
namespace {

std::atomic<long> g_contexts{0};

const char* kMeshVs = R"(#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_nrm;
layout(location = 2) in vec3 a_col;
uniform mat4 u_mvp;
out vec3 v_pos; out vec3 v_nrm; out vec3 v_col;
void main() { v_pos = a_pos; v_nrm = a_nrm; v_col = a_col; gl_Position = u_mvp * vec4(a_pos, 1.0); })";

// Headlight Lambert shading, two-sided: ambient 0.3 + diffuse 0.7 |n·l|, so a face seen head-on
// shows its colour exactly (no specular term to shift the colour-bar reading).
const char* kMeshFs = R"(#version 330 core
in vec3 v_pos; in vec3 v_nrm; in vec3 v_col;
uniform vec3 u_eye; uniform int u_lit;
out vec4 o_color;
void main() {
  vec3 c = v_col;
  if (u_lit != 0 && dot(v_nrm, v_nrm) > 0.0) {
    float d = abs(dot(normalize(v_nrm), normalize(u_eye - v_pos)));
    c *= 0.3 + 0.7 * d;
  }
  o_color = vec4(c, 1.0);
})";

const char* kOverlayVs = R"(#version 330 core
layout(location = 0) in vec2 a_xy;
layout(location = 2) in vec3 a_col;
uniform vec2 u_size;
out vec3 v_col;
void main() { v_col = a_col; gl_Position = vec4(a_xy.x / u_size.x * 2.0 - 1.0, 1.0 - a_xy.y / u_size.y * 2.0, 0.0, 1.0); })";

const char* kOverlayFs = R"(#version 330 core
in vec3 v_col; out vec4 o_color;
void main() { o_color = vec4(v_col, 1.0); })";

GLuint Compile(GLenum type, const char* src) {
  GLuint s = glCreateShader(type);
  glShaderSource(s, 1, &src, nullptr);
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024];
    glGetShaderInfoLog(s, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("ale::render::Renderer: shader compilation failed: ") + log);
  }
  return s;
}

GLuint Link(const char* vs, const char* fs) {
  GLuint p = glCreateProgram();
  GLuint a = Compile(GL_VERTEX_SHADER, vs), b = Compile(GL_FRAGMENT_SHADER, fs);
  glAttachShader(p, a);
  glAttachShader(p, b);
  glLinkProgram(p);
  glDeleteShader(a);
  glDeleteShader(b);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[1024];
    glGetProgramInfoLog(p, sizeof log, nullptr, log);
    throw std::runtime_error(std::string("ale::render::Renderer: shader link failed: ") + log);
  }
  return p;
}

// 2D triangles in pixels (x, y, r, g, b), the overlay's vertex format.
struct Overlay {
  std::vector<float> v;
  void Quad(float x0, float y0, float x1, float y1, const Rgb& c0, const Rgb& c1) {  // c0 top, c1 bottom
    const float q[6][5] = {{x0, y0, c0[0], c0[1], c0[2]}, {x1, y0, c0[0], c0[1], c0[2]}, {x1, y1, c1[0], c1[1], c1[2]},
                           {x0, y0, c0[0], c0[1], c0[2]}, {x1, y1, c1[0], c1[1], c1[2]}, {x0, y1, c1[0], c1[1], c1[2]}};
    for (const auto& p : q) v.insert(v.end(), p, p + 5);
  }
  void Tri(float x0, float y0, float x1, float y1, float x2, float y2, const Rgb& c) {
    const float q[3][5] = {{x0, y0, c[0], c[1], c[2]}, {x1, y1, c[0], c[1], c[2]}, {x2, y2, c[0], c[1], c[2]}};
    for (const auto& p : q) v.insert(v.end(), p, p + 5);
  }
  // Text via stb_easy_font: quads of 4 vertices (x, y, z, rgba8), 16 bytes each.
  void Text(const std::string& text, float x, float y, float scale, const Rgb& c) {
    static thread_local std::vector<char> buf(1 << 16);
    std::string t = text;
    unsigned char col[4] = {255, 255, 255, 255};
    const int quads = stb_easy_font_print(0, 0, t.data(), col, buf.data(), static_cast<int>(buf.size()));
    for (int q = 0; q < quads; ++q) {
      const float* p = reinterpret_cast<const float*>(buf.data() + q * 64);
      const float x0 = x + scale * p[0], y0 = y + scale * p[1];
      const float x1 = x + scale * p[8], y1 = y + scale * p[9];  // vertex 2 of the quad
      Quad(x0, y0, x1, y1, c, c);
    }
  }
  static float TextWidth(const std::string& text, float scale) {
    std::string t = text;
    return scale * stb_easy_font_width(t.data());
  }
};

Vec3f Add(const Vec3f& a, const Vec3f& b, float s = 1) { return {a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]}; }

// The floor as unlit triangles (fill, scale bar) and lines (grid); returns the scale bar's label
// anchor (world) in *label_at.
void AppendFloor(const Floor& f, const ViewCamera& cam, int w, int h, TriangleMesh* fill, std::vector<Polyline>* lines, Vec3f* label_at,
                 bool* have_label) {
  const Vec3f n{f.u[1] * f.v[2] - f.u[2] * f.v[1], f.u[2] * f.v[0] - f.u[0] * f.v[2], f.u[0] * f.v[1] - f.u[1] * f.v[0]};
  const auto P = [&](float a, float b, float lift = 0) { return Add(Add(Add(f.origin, f.u, a), f.v, b), n, lift); };
  const auto quad = [&](const Vec3f& a, const Vec3f& b, const Vec3f& c, const Vec3f& d, const Rgb& col) {
    const unsigned base = static_cast<unsigned>(fill->positions.size());
    for (const auto& p : {a, b, c, d}) {
      fill->positions.push_back(p);
      fill->normals.push_back({0, 0, 0});  // unlit
      fill->colors.push_back(col);
    }
    fill->triangles.push_back({base, base + 1, base + 2});
    fill->triangles.push_back({base, base + 2, base + 3});
  };
  quad(P(0, 0), P(f.size_u, 0), P(f.size_u, f.size_v), P(0, f.size_v), f.fill);
  const float s = f.spacing;
  const int nu = static_cast<int>(std::lround(f.size_u / s)), nv = static_cast<int>(std::lround(f.size_v / s));
  if (nu <= 400 && nv <= 400) {
    for (int i = 0; i <= nu; ++i) lines->push_back({{P(i * s, 0), P(i * s, f.size_v)}, f.line});
    for (int j = 0; j <= nv; ++j) lines->push_back({{P(0, j * s), P(f.size_u, j * s)}, f.line});
  }
  // Scale bar: one spacing along the front edge (lowest in the image), half a spacing in from its
  // left end.
  struct Edge {
    Vec3f a, along, inward;
    float length;
  };
  const Vec3f mu{-f.u[0], -f.u[1], -f.u[2]}, mv{-f.v[0], -f.v[1], -f.v[2]};
  const Edge edges[4] = {{P(0, 0), f.u, f.v, f.size_u},
                         {P(0, f.size_v), f.u, mv, f.size_u},
                         {P(0, 0), f.v, f.u, f.size_v},
                         {P(f.size_u, 0), f.v, mu, f.size_v}};
  int best = -1;
  float best_y = -1e30f;
  for (int e = 0; e < 4; ++e) {
    const Vec3f mid = Add(edges[e].a, edges[e].along, 0.5f * edges[e].length);
    float px, py;
    if (ProjectToPixel(cam, w, h, mid, &px, &py)) {
      // the lowest edge; of two about as low (a view from straight above), the longer one
      if (py > best_y + 2 || (py > best_y - 2 && edges[e].length > edges[best].length)) best_y = py, best = e;
    }
  }
  if (best < 0) return;
  Edge e = edges[best];
  if (e.length < 2 * s) return;
  {  // start at the end that is left in the image
    float x0, y0, x1, y1;
    if (ProjectToPixel(cam, w, h, e.a, &x0, &y0) && ProjectToPixel(cam, w, h, Add(e.a, e.along, e.length), &x1, &y1) &&
        x1 < x0) {
      e.a = Add(e.a, e.along, e.length);
      e.along = {-e.along[0], -e.along[1], -e.along[2]};
    }
  }
  const float lift = 2e-3f * std::max(f.size_u, f.size_v);
  const Vec3f a0 = Add(Add(Add(e.a, e.along, 0.5f * s), e.inward, 0.25f * s), n, lift);
  const Vec3f a1 = Add(a0, e.along, s), b0 = Add(a0, e.inward, 0.08f * s), b1 = Add(a1, e.inward, 0.08f * s);
  quad(a0, a1, b1, b0, {0.1f, 0.1f, 0.1f});
  *label_at = Add(a0, e.along, 0.5f * s);  // the label goes just below the bar's middle in the image
  *have_label = true;
}

std::string SpacingText(double s, const std::string& unit) {
  if (unit == "m" && s < 0.1) {
    const UnitScale us = ChooseUnitScale(s, unit);
    return FormatTick(s * us.factor, s * us.factor) + " " + us.unit;
  }
  return FormatTick(s, s) + " " + unit;
}

}  // namespace

void WritePng(const std::string& path, const Image& img, int level) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::runtime_error("ale::render::WritePng: cannot open '" + path + "': " + std::strerror(errno));
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info || setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    throw std::runtime_error("ale::render::WritePng: libpng failed writing '" + path + "'");
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, img.width, img.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, level);
  png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_SUB);  // one cheap filter, not the adaptive search
  png_write_info(png, info);
  png_set_filler(png, 0, PNG_FILLER_AFTER);  // input rows are RGBA: drop A
  std::vector<png_bytep> rows(img.height);
  for (int y = 0; y < img.height; ++y)
    rows[y] = const_cast<png_bytep>(img.rgba.data() + 4 * static_cast<std::size_t>(y) * img.width);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  if (std::fclose(f) != 0) throw std::runtime_error("ale::render::WritePng: cannot write '" + path + "'");
}

struct Renderer::Impl {
  OSMesaContext ctx = nullptr;
  int w = 0, h = 0;
  std::vector<GLubyte> buffer;  // OSMesa's colour buffer, rows from the bottom
  Image image;
  GLuint mesh_prog = 0, overlay_prog = 0, vao_mesh = 0, vao_overlay = 0, vbo = 0, ebo = 0, vbo_overlay = 0;
  int samples = 1;                                  // multisampling: colour samples per pixel
  GLuint fbo = 0, rb_color = 0, rb_depth = 0;       // the multisampled target (samples > 1)
  std::vector<float> verts;      // x y z nx ny nz r g b
  std::vector<unsigned> tris;
  std::vector<float> line_verts;  // same layout, GL_LINES pairs

  void MakeCurrent() {
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h))
      throw std::runtime_error("ale::render::Renderer: OSMesaMakeCurrent failed on " + std::to_string(w) + "x" +
                               std::to_string(h));
  }
  void AppendMesh(const TriangleMesh& m) {
    const unsigned base = static_cast<unsigned>(verts.size() / 9);
    for (std::size_t i = 0; i < m.positions.size(); ++i) {
      const auto& p = m.positions[i];
      const Vec3f n = m.lit && i < m.normals.size() ? m.normals[i] : Vec3f{0, 0, 0};
      const Rgb c = i < m.colors.size() ? m.colors[i] : Rgb{0.7f, 0.7f, 0.7f};
      verts.insert(verts.end(), {p[0], p[1], p[2], n[0], n[1], n[2], c[0], c[1], c[2]});
    }
    for (const auto& t : m.triangles) tris.insert(tris.end(), {base + t[0], base + t[1], base + t[2]});
  }
  void AppendLine(const Polyline& l) {
    const bool per_point = l.colors.size() == l.points.size();
    for (std::size_t i = 0; i + 1 < l.points.size(); ++i)
      for (std::size_t j : {i, i + 1}) {
        const Vec3f& p = l.points[j];
        const Rgb& c = per_point ? l.colors[j] : l.color;
        line_verts.insert(line_verts.end(), {p[0], p[1], p[2], 0, 0, 0, c[0], c[1], c[2]});
      }
  }
};

Renderer::Renderer(int width, int height, int samples) : impl_(std::make_unique<Impl>()) {
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    throw std::invalid_argument("ale::render::Renderer: image size " + std::to_string(width) + "x" +
                                std::to_string(height) + " is outside 16..8192");
  Impl& d = *impl_;
  d.w = width;
  d.h = height;
  const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                         OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
  d.ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!d.ctx)
    throw std::runtime_error("ale::render::Renderer: OSMesaCreateContextAttribs gave no OpenGL 3.3 core context "
                             "(is libosmesa6 installed? try GALLIUM_DRIVER=llvmpipe)");
  ++g_contexts;
  d.buffer.assign(static_cast<std::size_t>(width) * height * 4, 0);
  d.MakeCurrent();
  d.mesh_prog = Link(kMeshVs, kMeshFs);
  d.overlay_prog = Link(kOverlayVs, kOverlayFs);
  glGenVertexArrays(1, &d.vao_mesh);
  glGenVertexArrays(1, &d.vao_overlay);
  glGenBuffers(1, &d.vbo);
  glGenBuffers(1, &d.ebo);
  glGenBuffers(1, &d.vbo_overlay);
  d.image.width = width;
  d.image.height = height;
  d.image.rgba.resize(d.buffer.size());
  // Anti-aliasing by multisampling: draw into a multisampled framebuffer, resolve it into
  // OSMesa's buffer with one blit (llvmpipe supports up to GL_MAX_SAMPLES samples).
  GLint max_samples = 1;
  glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
  d.samples = std::max(1, std::min(samples, static_cast<int>(max_samples)));
  if (d.samples > 1) {
    glGenFramebuffers(1, &d.fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, d.fbo);
    glGenRenderbuffers(1, &d.rb_color);
    glBindRenderbuffer(GL_RENDERBUFFER, d.rb_color);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, d.samples, GL_RGBA8, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, d.rb_color);
    glGenRenderbuffers(1, &d.rb_depth);
    glBindRenderbuffer(GL_RENDERBUFFER, d.rb_depth);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, d.samples, GL_DEPTH_COMPONENT24, width, height);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, d.rb_depth);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {  // draw without AA then
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
      glDeleteFramebuffers(1, &d.fbo);
      glDeleteRenderbuffers(1, &d.rb_color);
      glDeleteRenderbuffers(1, &d.rb_depth);
      d.fbo = 0;
      d.samples = 1;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  glGetError();  // a refused sample count is not an error of the first frame
}

Renderer::~Renderer() {
  if (impl_ && impl_->ctx) OSMesaDestroyContext(impl_->ctx);
}

int Renderer::width() const { return impl_->w; }
int Renderer::samples() const { return impl_->samples; }
int Renderer::height() const { return impl_->h; }
long Renderer::ContextsCreated() { return g_contexts.load(); }

const Image& Renderer::Render(const Snapshot& s, const ViewCamera& cam) {
  Impl& d = *impl_;
  d.MakeCurrent();
  d.verts.clear();
  d.tris.clear();
  d.line_verts.clear();
  for (const auto& m : s.meshes) d.AppendMesh(m);
  {
    TriangleMesh rigid;
    std::vector<Polyline> rigid_lines;
    for (const auto& p : s.rigid) TessellatePrimitive(p, &rigid, &rigid_lines);
    d.AppendMesh(rigid);
    for (const auto& l : rigid_lines) d.AppendLine(l);
  }
  for (const auto& l : s.lines) d.AppendLine(l);
  Vec3f scale_label_at{0, 0, 0};
  bool have_scale_label = false;
  if (s.floor.visible) {
    TriangleMesh fill;
    std::vector<Polyline> grid;
    AppendFloor(s.floor, cam, d.w, d.h, &fill, &grid, &scale_label_at, &have_scale_label);
    d.AppendMesh(fill);
    for (const auto& l : grid) d.AppendLine(l);
  }

  // Depth range from the scene's bounds around the eye.
  Vec3f lo{-1, -1, -1}, hi{1, 1, 1};
  CalcBounds(s, &lo, &hi);
  float dist = 0, radius = 0;
  for (int k = 0; k < 3; ++k) {
    const float c = 0.5f * (lo[k] + hi[k]) - cam.eye[k];
    dist += c * c;
    radius += 0.25f * (hi[k] - lo[k]) * (hi[k] - lo[k]);
  }
  dist = std::sqrt(dist);
  radius = std::sqrt(radius) + 1e-6f;
  const float z_far = dist + 2 * radius, z_near = std::max(z_far * 1e-4f, dist - 2 * radius);
  const float aspect = static_cast<float>(d.w) / d.h;
  const auto mvp = ViewProjection(cam, aspect, z_near, z_far);

  glBindFramebuffer(GL_FRAMEBUFFER, d.fbo);  // 0 (OSMesa's buffer) without multisampling
  glViewport(0, 0, d.w, d.h);
  glClearColor(s.background[0], s.background[1], s.background[2], 1);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);

  glUseProgram(d.mesh_prog);
  glUniformMatrix4fv(glGetUniformLocation(d.mesh_prog, "u_mvp"), 1, GL_FALSE, mvp.data());
  glUniform3f(glGetUniformLocation(d.mesh_prog, "u_eye"), cam.eye[0], cam.eye[1], cam.eye[2]);
  const GLint u_lit = glGetUniformLocation(d.mesh_prog, "u_lit");
  glBindVertexArray(d.vao_mesh);
  glBindBuffer(GL_ARRAY_BUFFER, d.vbo);
  for (int a = 0; a < 3; ++a) {
    glEnableVertexAttribArray(a);
    glVertexAttribPointer(a, 3, GL_FLOAT, GL_FALSE, 9 * sizeof(float), reinterpret_cast<void*>(3 * a * sizeof(float)));
  }
  if (!d.tris.empty()) {
    glBufferData(GL_ARRAY_BUFFER, d.verts.size() * sizeof(float), d.verts.data(), GL_STREAM_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, d.ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, d.tris.size() * sizeof(unsigned), d.tris.data(), GL_STREAM_DRAW);
    glUniform1i(u_lit, 1);
    glEnable(GL_POLYGON_OFFSET_FILL);  // faces a little behind, so edges on them win the depth test
    glPolygonOffset(1.0f, 1.0f);
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(d.tris.size()), GL_UNSIGNED_INT, nullptr);
    glDisable(GL_POLYGON_OFFSET_FILL);
  }
  if (!d.line_verts.empty()) {
    glBufferData(GL_ARRAY_BUFFER, d.line_verts.size() * sizeof(float), d.line_verts.data(), GL_STREAM_DRAW);
    glUniform1i(u_lit, 0);
    glDrawArrays(GL_LINES, 0, static_cast<GLsizei>(d.line_verts.size() / 9));
  }

  // Overlay in pixels: time stamp, colour bar, labels.
  Overlay ov;
  const float ui = std::max(1.0f, d.h / 360.0f);
  const Rgb ink{0, 0, 0};
  if (s.show_time) {
    std::string t = s.time_text;
    if (t.empty()) {
      char b[64];
      std::snprintf(b, sizeof b, "t = %.3f s", s.time);
      t = b;
    }
    ov.Text(t, 8 * ui, 8 * ui, 2 * ui, ink);
  }
  for (std::size_t i = 0; i < s.caption.size(); ++i)
    ov.Text(s.caption[i], 8 * ui, (s.show_time ? 26 : 8) * ui + 13 * ui * i, 1.5f * ui, ink);
  if (have_scale_label) {
    float px, py;
    if (ProjectToPixel(cam, d.w, d.h, scale_label_at, &px, &py) && px > 0 && px < d.w && py > 0 && py < d.h) {
      const std::string text = SpacingText(s.floor.spacing, s.floor.unit);
      const float ts = 1.5f * ui;
      ov.Text(text, px - 0.5f * Overlay::TextWidth(text, ts), py + 4 * ui, ts, ink);
    }
  }
  if (s.floor.visible) {
    const std::string text = "grid " + SpacingText(s.floor.spacing, s.floor.unit);
    ov.Text(text, 8 * ui, d.h - 18 * ui, 1.5f * ui, ink);
  }
  if (s.color_bar.visible) {
    const float bw = 12 * ui, x1 = d.w - 75 * ui, x0 = x1 - bw;
    const float y0 = 0.2f * d.h, y1 = 0.8f * d.h;
    constexpr int kSteps = 64;
    for (int i = 0; i < kSteps; ++i) {
      const float ya = y0 + (y1 - y0) * i / kSteps, yb = y0 + (y1 - y0) * (i + 1) / kSteps;
      ov.Quad(x0, ya, x1, yb, MapColor(1.0 - double(i) / kSteps), MapColor(1.0 - double(i + 1) / kSteps));
    }
    const float lw = std::max(1.0f, ui * 0.5f);
    ov.Quad(x0 - lw, y0 - lw, x1 + lw, y0, ink, ink);
    ov.Quad(x0 - lw, y1, x1 + lw, y1 + lw, ink, ink);
    ov.Quad(x0 - lw, y0, x0, y1, ink, ink);
    ov.Quad(x1, y0, x1 + lw, y1, ink, ink);
    const auto& b = s.color_bar;
    if (b.over) ov.Tri(x0, y0 - 2 * lw, x1, y0 - 2 * lw, 0.5f * (x0 + x1), y0 - 2 * lw - bw, MapColor(1.0));
    if (b.under) ov.Tri(x0, y1 + 2 * lw, x1, y1 + 2 * lw, 0.5f * (x0 + x1), y1 + 2 * lw + bw, MapColor(0.0));
    const std::string title = b.name + (b.unit.empty() || b.unit == "-" ? "" : " [" + b.unit + "]");
    const float ts = 1.5f * ui;
    ov.Text(title, std::max(2.0f, d.w - 8 * ui - Overlay::TextWidth(title, ts)), y0 - 22 * ui - (b.over ? bw : 0), ts, ink);
    std::vector<double> ticks = b.ticks;
    if (ticks.empty())
      for (int k = 0; k <= 4; ++k) ticks.push_back(b.lo + (b.hi - b.lo) * k / 4.0);
    const double step = ticks.size() > 1 ? std::abs(ticks[1] - ticks[0]) * b.label_scale : 1.0;
    for (double v : ticks) {
      if (!(b.hi > b.lo) || v < b.lo - 1e-9 * (b.hi - b.lo) || v > b.hi + 1e-9 * (b.hi - b.lo)) continue;
      const float y = y1 - (y1 - y0) * static_cast<float>((v - b.lo) / (b.hi - b.lo));
      ov.Quad(x1, y - 0.5f * lw, x1 + 3 * ui, y + 0.5f * lw, ink, ink);
      ov.Text(FormatTick(v * b.label_scale, step), x1 + 5 * ui, y - 3 * ts, ts, ink);
    }
  }
  for (const auto& l : s.labels) ov.Text(l.text, l.x, l.y, l.scale, l.color);
  if (!ov.v.empty()) {
    glDisable(GL_DEPTH_TEST);
    glUseProgram(d.overlay_prog);
    glUniform2f(glGetUniformLocation(d.overlay_prog, "u_size"), static_cast<float>(d.w), static_cast<float>(d.h));
    glBindVertexArray(d.vao_overlay);
    glBindBuffer(GL_ARRAY_BUFFER, d.vbo_overlay);
    glBufferData(GL_ARRAY_BUFFER, ov.v.size() * sizeof(float), ov.v.data(), GL_STREAM_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 5 * sizeof(float), nullptr);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 3, GL_FLOAT, GL_FALSE, 5 * sizeof(float), reinterpret_cast<void*>(2 * sizeof(float)));
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(ov.v.size() / 5));
  }
  if (d.fbo) {  // resolve the samples into OSMesa's buffer
    glBindFramebuffer(GL_READ_FRAMEBUFFER, d.fbo);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glBlitFramebuffer(0, 0, d.w, d.h, 0, 0, d.w, d.h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  glFinish();
  const GLenum err = glGetError();
  if (err != GL_NO_ERROR)
    throw std::runtime_error("ale::render::Renderer::Render: OpenGL error " + std::to_string(err));
  const std::size_t row = 4 * static_cast<std::size_t>(d.w);
  for (int y = 0; y < d.h; ++y)
    std::memcpy(d.image.rgba.data() + y * row, d.buffer.data() + (d.h - 1 - y) * row, row);
  return d.image;
}

}  // namespace ale::render
