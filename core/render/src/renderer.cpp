// The scene renderer: an OSMesa OpenGL 3.3 core context drawing into a multisampled
// framebuffer (anti-aliased edges), resolved and read back top row first.
#include <spacearm/render/drawing.hpp>

#include <spacearm/dynamics.hpp>

#include "geometry.hpp"
#include "geometry3d.hpp"

#include <Eigen/Geometry>
#include "painter_canvas.hpp"

#include <GL/osmesa.h>

#include <QFontMetricsF>
#include <QImage>
#include <QPainter>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace spacearm::render {

using detail::Mesh;

Vector2d worldToPixel(const View& view, int width_px, int height_px, const Vector2d& p) {
  const double s = width_px / view.width_m;
  return Vector2d(0.5 * width_px + (p.x() - view.centre.x()) * s, 0.5 * height_px - (p.y() - view.centre.y()) * s);
}

Vector2d pixelToWorld(const View& view, int width_px, int height_px, const Vector2d& px) {
  const double s = width_px / view.width_m;
  return Vector2d(view.centre.x() + (px.x() - 0.5 * width_px) / s, view.centre.y() - (px.y() - 0.5 * height_px) / s);
}

namespace {

constexpr int kMaxSide = 4096;

/// OpenGL entry points, fetched from OSMesa itself: a process that also links a system
/// libGL (the GUI) would otherwise bind these names to that library's dispatch.
struct GlApi {
  PFNGLATTACHSHADERPROC AttachShader = nullptr;
  PFNGLBINDBUFFERPROC BindBuffer = nullptr;
  PFNGLBINDFRAMEBUFFERPROC BindFramebuffer = nullptr;
  PFNGLBINDRENDERBUFFERPROC BindRenderbuffer = nullptr;
  PFNGLBINDVERTEXARRAYPROC BindVertexArray = nullptr;
  PFNGLBLENDFUNCSEPARATEPROC BlendFuncSeparate = nullptr;
  PFNGLBLITFRAMEBUFFERPROC BlitFramebuffer = nullptr;
  PFNGLBUFFERDATAPROC BufferData = nullptr;
  PFNGLCHECKFRAMEBUFFERSTATUSPROC CheckFramebufferStatus = nullptr;
  decltype(&::glClear) Clear = nullptr;
  decltype(&::glClearColor) ClearColor = nullptr;
  PFNGLCOMPILESHADERPROC CompileShader = nullptr;
  PFNGLCREATEPROGRAMPROC CreateProgram = nullptr;
  PFNGLCREATESHADERPROC CreateShader = nullptr;
  PFNGLDELETEBUFFERSPROC DeleteBuffers = nullptr;
  PFNGLDELETEFRAMEBUFFERSPROC DeleteFramebuffers = nullptr;
  PFNGLDELETEPROGRAMPROC DeleteProgram = nullptr;
  PFNGLDELETERENDERBUFFERSPROC DeleteRenderbuffers = nullptr;
  PFNGLDELETESHADERPROC DeleteShader = nullptr;
  PFNGLDELETEVERTEXARRAYSPROC DeleteVertexArrays = nullptr;
  decltype(&::glDisable) Disable = nullptr;
  decltype(&::glDrawArrays) DrawArrays = nullptr;
  decltype(&::glEnable) Enable = nullptr;
  PFNGLENABLEVERTEXATTRIBARRAYPROC EnableVertexAttribArray = nullptr;
  decltype(&::glFinish) Finish = nullptr;
  PFNGLFRAMEBUFFERRENDERBUFFERPROC FramebufferRenderbuffer = nullptr;
  PFNGLGENBUFFERSPROC GenBuffers = nullptr;
  PFNGLGENFRAMEBUFFERSPROC GenFramebuffers = nullptr;
  PFNGLGENRENDERBUFFERSPROC GenRenderbuffers = nullptr;
  PFNGLGENVERTEXARRAYSPROC GenVertexArrays = nullptr;
  decltype(&::glGetError) GetError = nullptr;
  decltype(&::glGetIntegerv) GetIntegerv = nullptr;
  PFNGLGETPROGRAMIVPROC GetProgramiv = nullptr;
  PFNGLGETSHADERINFOLOGPROC GetShaderInfoLog = nullptr;
  PFNGLGETSHADERIVPROC GetShaderiv = nullptr;
  PFNGLGETUNIFORMLOCATIONPROC GetUniformLocation = nullptr;
  PFNGLLINKPROGRAMPROC LinkProgram = nullptr;
  decltype(&::glPixelStorei) PixelStorei = nullptr;
  decltype(&::glReadPixels) ReadPixels = nullptr;
  PFNGLRENDERBUFFERSTORAGEPROC RenderbufferStorage = nullptr;
  PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC RenderbufferStorageMultisample = nullptr;
  PFNGLSHADERSOURCEPROC ShaderSource = nullptr;
  PFNGLUNIFORM2FPROC Uniform2f = nullptr;
  PFNGLUNIFORM3FPROC Uniform3f = nullptr;
  PFNGLUNIFORMMATRIX4FVPROC UniformMatrix4fv = nullptr;
  PFNGLUSEPROGRAMPROC UseProgram = nullptr;
  PFNGLVERTEXATTRIBPOINTERPROC VertexAttribPointer = nullptr;
  decltype(&::glViewport) Viewport = nullptr;

  void load() {
    bool ok = true;
    auto get = [&ok](auto& fn, const char* name) {
      fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(OSMesaGetProcAddress(name));
      ok &= fn != nullptr;
    };
    get(AttachShader, "glAttachShader");
    get(BindBuffer, "glBindBuffer");
    get(BindFramebuffer, "glBindFramebuffer");
    get(BindRenderbuffer, "glBindRenderbuffer");
    get(BindVertexArray, "glBindVertexArray");
    get(BlendFuncSeparate, "glBlendFuncSeparate");
    get(BlitFramebuffer, "glBlitFramebuffer");
    get(BufferData, "glBufferData");
    get(CheckFramebufferStatus, "glCheckFramebufferStatus");
    get(Clear, "glClear");
    get(ClearColor, "glClearColor");
    get(CompileShader, "glCompileShader");
    get(CreateProgram, "glCreateProgram");
    get(CreateShader, "glCreateShader");
    get(DeleteBuffers, "glDeleteBuffers");
    get(DeleteFramebuffers, "glDeleteFramebuffers");
    get(DeleteProgram, "glDeleteProgram");
    get(DeleteRenderbuffers, "glDeleteRenderbuffers");
    get(DeleteShader, "glDeleteShader");
    get(DeleteVertexArrays, "glDeleteVertexArrays");
    get(Disable, "glDisable");
    get(DrawArrays, "glDrawArrays");
    get(Enable, "glEnable");
    get(EnableVertexAttribArray, "glEnableVertexAttribArray");
    get(Finish, "glFinish");
    get(FramebufferRenderbuffer, "glFramebufferRenderbuffer");
    get(GenBuffers, "glGenBuffers");
    get(GenFramebuffers, "glGenFramebuffers");
    get(GenRenderbuffers, "glGenRenderbuffers");
    get(GenVertexArrays, "glGenVertexArrays");
    get(GetError, "glGetError");
    get(GetIntegerv, "glGetIntegerv");
    get(GetProgramiv, "glGetProgramiv");
    get(GetShaderInfoLog, "glGetShaderInfoLog");
    get(GetShaderiv, "glGetShaderiv");
    get(GetUniformLocation, "glGetUniformLocation");
    get(LinkProgram, "glLinkProgram");
    get(PixelStorei, "glPixelStorei");
    get(ReadPixels, "glReadPixels");
    get(RenderbufferStorage, "glRenderbufferStorage");
    get(RenderbufferStorageMultisample, "glRenderbufferStorageMultisample");
    get(ShaderSource, "glShaderSource");
    get(Uniform2f, "glUniform2f");
    get(Uniform3f, "glUniform3f");
    get(UniformMatrix4fv, "glUniformMatrix4fv");
    get(UseProgram, "glUseProgram");
    get(VertexAttribPointer, "glVertexAttribPointer");
    get(Viewport, "glViewport");
    if (!ok) throw std::runtime_error("OSMesa lacks an OpenGL 3.3 entry point");
  }
};

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec2 pos;
layout(location = 1) in vec4 col;
uniform vec2 size;
out vec4 vcol;
void main() {
  gl_Position = vec4(pos.x / size.x * 2.0 - 1.0, 1.0 - pos.y / size.y * 2.0, 0.0, 1.0);
  vcol = col;
}
)";

const char* kFragmentShader = R"(#version 330 core
in vec4 vcol;
out vec4 frag;
void main() { frag = vcol; }
)";

/// The 3-D scene: world positions through one view-projection matrix, a head light
/// (Lambert, two-sided, so thin panels light from either side) with a little Blinn-Phong
/// highlight; a zero normal is drawn in its flat colour.
const char* kVertexShader3d = R"(#version 330 core
layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec4 col;
uniform mat4 mvp;
out vec3 vpos;
out vec3 vnormal;
out vec4 vcol;
void main() {
  gl_Position = mvp * vec4(pos, 1.0);
  vpos = pos;
  vnormal = normal;
  vcol = col;
}
)";

const char* kFragmentShader3d = R"(#version 330 core
in vec3 vpos;
in vec3 vnormal;
in vec4 vcol;
uniform vec3 eye;
uniform vec3 light;
out vec4 frag;
void main() {
  float len = length(vnormal);
  if (len < 1e-6) { frag = vcol; return; }
  vec3 n = vnormal / len;
  vec3 v = normalize(eye - vpos);
  if (dot(n, v) < 0.0) n = -n;
  vec3 l = normalize(light);
  float diffuse = max(dot(n, l), 0.0);
  float highlight = pow(max(dot(n, normalize(l + v)), 0.0), 40.0);
  frag = vec4(vcol.rgb * (0.28 + 0.72 * diffuse) + vec3(0.22 * highlight), vcol.a);
}
)";

GLuint compile(const GlApi& gl, GLenum type, const char* src) {
  GLuint s = gl.CreateShader(type);
  gl.ShaderSource(s, 1, &src, nullptr);
  gl.CompileShader(s);
  GLint ok = 0;
  gl.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[1024] = {0};
    gl.GetShaderInfoLog(s, sizeof log, nullptr, log);
    gl.DeleteShader(s);
    throw std::runtime_error(std::string("shader compilation failed: ") + log);
  }
  return s;
}

}  // namespace

struct OffscreenRenderer::Impl {
  int w = 0, h = 0, samples = 0;
  GlApi gl;
  OSMesaContext ctx = nullptr;
  std::vector<std::uint8_t> buffer;  // OSMesa's own colour buffer (unused for drawing)
  GLuint program = 0, vao = 0, vbo = 0;
  GLuint program3d = 0, vao3d = 0, vbo3d = 0;
  GLuint msFbo = 0, msColour = 0, msDepth = 0, fbo = 0, colour = 0, depth = 0;
  GLint sizeLoc = -1, mvpLoc = -1, eyeLoc = -1, lightLoc = -1;

  GLuint link(const char* vertex, const char* fragment) {
    GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex), fs = compile(gl, GL_FRAGMENT_SHADER, fragment);
    GLuint p = gl.CreateProgram();
    gl.AttachShader(p, vs);
    gl.AttachShader(p, fs);
    gl.LinkProgram(p);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = 0;
    gl.GetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("shader program link failed");
    return p;
  }

  void makeCurrent() {
    if (!OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h))
      throw std::runtime_error("OSMesaMakeCurrent failed");
  }

  void init() {
    const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 0, OSMESA_STENCIL_BITS, 0,
                           OSMESA_ACCUM_BITS, 0, OSMESA_PROFILE, OSMESA_CORE_PROFILE,
                           OSMESA_CONTEXT_MAJOR_VERSION, 3, OSMESA_CONTEXT_MINOR_VERSION, 3, 0};
    ctx = OSMesaCreateContextAttribs(attribs, nullptr);
    if (!ctx) throw std::runtime_error("OSMesa could not create an OpenGL 3.3 core context");
    buffer.assign(static_cast<std::size_t>(w) * h * 4, 0);
    makeCurrent();
    gl.load();
    program = link(kVertexShader, kFragmentShader);
    sizeLoc = gl.GetUniformLocation(program, "size");
    program3d = link(kVertexShader3d, kFragmentShader3d);
    mvpLoc = gl.GetUniformLocation(program3d, "mvp");
    eyeLoc = gl.GetUniformLocation(program3d, "eye");
    lightLoc = gl.GetUniformLocation(program3d, "light");

    gl.GenVertexArrays(1, &vao);
    gl.BindVertexArray(vao);
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.EnableVertexAttribArray(0);
    gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(1);
    gl.VertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(2 * sizeof(float)));
    gl.GenVertexArrays(1, &vao3d);
    gl.BindVertexArray(vao3d);
    gl.GenBuffers(1, &vbo3d);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo3d);
    const GLsizei stride3d = detail::Mesh3d::kFloats * sizeof(float);
    for (GLuint a = 0; a < 3; ++a) {
      gl.EnableVertexAttribArray(a);
      gl.VertexAttribPointer(a, a == 2 ? 4 : 3, GL_FLOAT, GL_FALSE, stride3d, reinterpret_cast<void*>(3 * a * sizeof(float)));
    }

    GLint maxSamples = 0;
    gl.GetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    samples = std::clamp(maxSamples, 0, 8);

    gl.GenRenderbuffers(1, &colour);
    gl.BindRenderbuffer(GL_RENDERBUFFER, colour);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl.GenFramebuffers(1, &fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
    gl.GenRenderbuffers(1, &depth);
    gl.BindRenderbuffer(GL_RENDERBUFFER, depth);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, w, h);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth);
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("off-screen framebuffer incomplete");
    if (samples > 1) {
      gl.GenRenderbuffers(1, &msColour);
      gl.BindRenderbuffer(GL_RENDERBUFFER, msColour);
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
      gl.GenFramebuffers(1, &msFbo);
      gl.BindFramebuffer(GL_FRAMEBUFFER, msFbo);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msColour);
      gl.GenRenderbuffers(1, &msDepth);
      gl.BindRenderbuffer(GL_RENDERBUFFER, msDepth);
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msDepth);
      if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        // Fall back to no multisampling rather than failing.
        gl.DeleteFramebuffers(1, &msFbo);
        gl.DeleteRenderbuffers(1, &msColour);
        gl.DeleteRenderbuffers(1, &msDepth);
        msFbo = msColour = msDepth = 0;
        samples = 0;
      }
    }
    if (gl.GetError() != GL_NO_ERROR) throw std::runtime_error("OpenGL setup failed");
  }

  ~Impl() {
    if (!ctx) return;
    if (OSMesaMakeCurrent(ctx, buffer.data(), GL_UNSIGNED_BYTE, w, h)) {
      if (msFbo) gl.DeleteFramebuffers(1, &msFbo);
      if (msColour) gl.DeleteRenderbuffers(1, &msColour);
      if (fbo) gl.DeleteFramebuffers(1, &fbo);
      if (colour) gl.DeleteRenderbuffers(1, &colour);
      if (msDepth) gl.DeleteRenderbuffers(1, &msDepth);
      if (depth) gl.DeleteRenderbuffers(1, &depth);
      if (vbo3d) gl.DeleteBuffers(1, &vbo3d);
      if (vao3d) gl.DeleteVertexArrays(1, &vao3d);
      if (program3d) gl.DeleteProgram(program3d);
      if (vbo) gl.DeleteBuffers(1, &vbo);
      if (vao) gl.DeleteVertexArrays(1, &vao);
      if (program) gl.DeleteProgram(program);
    }
    OSMesaDestroyContext(ctx);
  }

  void begin(std::uint32_t background) {
    makeCurrent();
    gl.BindFramebuffer(GL_FRAMEBUFFER, msFbo ? msFbo : fbo);
    gl.Viewport(0, 0, w, h);
    const auto bg = detail::rgba(background);
    gl.ClearColor(bg.r, bg.g, bg.b, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    gl.Enable(GL_BLEND);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl.Disable(GL_CULL_FACE);
  }

  Image draw(const Mesh& mesh, std::uint32_t background) {
    begin(background);
    gl.Disable(GL_DEPTH_TEST);
    gl.UseProgram(program);
    gl.Uniform2f(sizeLoc, static_cast<float>(w), static_cast<float>(h));
    gl.BindVertexArray(vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.data().size() * sizeof(float)), mesh.data().data(),
                 GL_STREAM_DRAW);
    gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh.vertices()));
    return readBack();
  }

  Image draw(const detail::Mesh3d& mesh, const OrbitView& view, std::uint32_t background) {
    begin(background);
    gl.Enable(GL_DEPTH_TEST);
    gl.UseProgram(program3d);
    const Eigen::Matrix4f mvp = detail::viewProjection(view, w, h).cast<float>();  // column-major, as GL reads it
    gl.UniformMatrix4fv(mvpLoc, 1, GL_FALSE, mvp.data());
    const Vector3d eye = detail::eyePosition(view);
    // The light comes from over the viewer's right shoulder.
    const Vector3d forward = (view.target - eye).normalized(), right = forward.cross(Vector3d::UnitZ()).normalized();
    const Vector3d light = -forward + 0.5 * right + 0.6 * right.cross(forward);
    gl.Uniform3f(eyeLoc, static_cast<float>(eye.x()), static_cast<float>(eye.y()), static_cast<float>(eye.z()));
    gl.Uniform3f(lightLoc, static_cast<float>(light.x()), static_cast<float>(light.y()), static_cast<float>(light.z()));
    gl.BindVertexArray(vao3d);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo3d);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.data().size() * sizeof(float)), mesh.data().data(),
                 GL_STREAM_DRAW);
    gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh.vertices()));
    gl.Disable(GL_DEPTH_TEST);
    return readBack();
  }

  Image readBack() {
    if (msFbo) {
      gl.BindFramebuffer(GL_READ_FRAMEBUFFER, msFbo);
      gl.BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo);
      gl.BlitFramebuffer(0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    Image im;
    im.width = w;
    im.height = h;
    im.rgba.resize(static_cast<std::size_t>(w) * h * 4);
    std::vector<std::uint8_t> bottomUp(im.rgba.size());
    gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    gl.Finish();
    if (gl.GetError() != GL_NO_ERROR) throw std::runtime_error("OpenGL drawing failed");
    const std::size_t stride = static_cast<std::size_t>(w) * 4;
    for (int y = 0; y < h; ++y)
      std::copy_n(&bottomUp[(h - 1 - y) * stride], stride, &im.rgba[y * stride]);
    for (std::size_t i = 3; i < im.rgba.size(); i += 4) im.rgba[i] = 255;
    return im;
  }
};

OffscreenRenderer::OffscreenRenderer(int width_px, int height_px) : impl_(std::make_unique<Impl>()) {
  if (width_px <= 0 || height_px <= 0 || width_px > kMaxSide || height_px > kMaxSide)
    throw InputError("image size must be 1..4096 pixels on each side, got " + std::to_string(width_px) + "x" +
                     std::to_string(height_px));
  impl_->w = width_px;
  impl_->h = height_px;
  impl_->init();
}

OffscreenRenderer::~OffscreenRenderer() = default;
namespace {

/// The scene's text and the decorations' boxes, drawn over the rendered pixels with
/// QPainter: the labels, the caption at the top left and the legend at the top right. `ts`
/// scales the text (1: about 7-pixel capitals).
void drawOverlay(Image& im, const Decorations& deco, const std::vector<SceneLabel>& labels, double u, int ts) {
  if (labels.empty() && deco.caption.empty() && deco.legend.empty()) return;
  detail::ensureGuiApplication();
  // The rendered image is opaque, so its pixels are the same premultiplied or not.
  QImage q(im.rgba.data(), im.width, im.height, im.width * 4, QImage::Format_RGBA8888_Premultiplied);
  detail::setDocumentResolution(q);
  QPainter p(&q);
  p.setRenderHint(QPainter::Antialiasing);
  p.setRenderHint(QPainter::TextAntialiasing);
  const QFont font = detail::documentFont(10.0 * ts);
  const QFontMetricsF fm(font, &q);
  p.setFont(font);
  const auto colour = detail::colourOf;
  const double cap = fm.capHeight(), pad = std::round(8 * u), boxPad = 3 * ts;
  const QColor text = colour(0xE6E9EFFF), shade = colour(0x000000A0);
  for (const auto& l : labels) {
    const QString label = QString::fromStdString(l.text);
    p.setPen(colour(l.colour));
    p.drawText(QPointF(l.bottom_centre.x() - 0.5 * fm.horizontalAdvance(label), l.bottom_centre.y()), label);
  }
  if (!deco.caption.empty()) {
    const QString caption = QString::fromStdString(deco.caption);
    p.fillRect(QRectF(pad - boxPad, pad - boxPad, fm.horizontalAdvance(caption) + 2 * boxPad, cap + 2 * boxPad), shade);
    p.setPen(text);
    p.drawText(QPointF(pad, pad + cap), caption);
  }
  if (!deco.legend.empty()) {
    double tw = 0;
    for (const auto& e : deco.legend) tw = std::max(tw, fm.horizontalAdvance(QString::fromStdString(e.label)));
    const double sw = 12 * ts, gap = 4 * ts, line = cap + 5 * ts;
    const double boxW = sw + gap + tw + 2 * boxPad, boxH = deco.legend.size() * line + boxPad;
    const double x0 = im.width - pad - boxW, y0 = pad - boxPad;
    p.fillRect(QRectF(x0, y0, boxW, boxH), shade);
    for (std::size_t i = 0; i < deco.legend.size(); ++i) {
      const double y = y0 + 4 * ts + i * line;
      p.fillRect(QRectF(x0 + boxPad, y + 0.5 * cap - ts, sw, std::max(2, 2 * ts)), colour(deco.legend[i].colour));
      p.setPen(text);
      p.drawText(QPointF(x0 + boxPad + sw + gap, y + cap), QString::fromStdString(deco.legend[i].label));
    }
  }
}

}  // namespace

int OffscreenRenderer::width() const { return impl_->w; }
int OffscreenRenderer::height() const { return impl_->h; }

Image OffscreenRenderer::render(const SceneContent& content, const View& view) {
  return render(content, view, Decorations{});
}

Image OffscreenRenderer::render(const SceneContent& content, const View& view, const Decorations& deco) {
  const int w = impl_->w, h = impl_->h;
  const Drawing drawing = sceneDrawing(content, view, w, h, SceneLayers{deco.grid, deco.scale_bar});
  Mesh mesh;
  mesh.add(drawing);
  Image im = impl_->draw(mesh, Palette::background);
  const double u = std::max(1.0, std::min(w, h) / 500.0);
  const int ts = deco.text_scale > 0 ? deco.text_scale : std::max(1, static_cast<int>(std::lround(std::min(w, h) / 380.0)));
  drawOverlay(im, deco, drawing.labels, u, ts);
  return im;
}

Image OffscreenRenderer::render(const SpatialSceneContent& content, const OrbitView& view, const Decorations& deco) {
  const detail::Mesh3d mesh = detail::spatialSceneMesh(content);
  Image im = impl_->draw(mesh, view, Palette::background);
  const int w = impl_->w, h = impl_->h;
  const double u = std::max(1.0, std::min(w, h) / 500.0);
  const int ts = deco.text_scale > 0 ? deco.text_scale : std::max(1, static_cast<int>(std::lround(std::min(w, h) / 380.0)));
  drawOverlay(im, deco, {}, u, ts);
  return im;
}

}  // namespace spacearm::render
