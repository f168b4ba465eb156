// The scene renderer: an OSMesa OpenGL 3.3 core context drawing into a multisampled
// framebuffer (anti-aliased edges), resolved and read back top row first.
#include <spacearm/render/scene.hpp>

#include <spacearm/dynamics.hpp>

#include "geometry.hpp"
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
using detail::mix;
using detail::rgba;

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

/// Side of the satellite's square body: the mount sits on a face, within sensible bounds.
double bodySide(const SystemParams& sys) {
  const Vector2d m = sys.satellite.mount;
  const double half = std::max(std::abs(m.x()), std::abs(m.y()));
  if (!(half > 0.05)) return 0.5;
  return std::clamp(2.0 * half, 0.2, 3.0);
}

double armLength(const SystemParams& sys) {
  double l = 0;
  for (const auto& link : sys.links) l += link.length;
  return l;
}

Vector2d rotate(const Vector2d& v, double a) {
  const double c = std::cos(a), s = std::sin(a);
  return Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

/// Corners of the body and the panels in the satellite frame, for framing the view.
std::vector<Vector2d> satelliteOutline(const SystemParams& sys) {
  const double b = bodySide(sys);
  const double reach_y = 0.5 * b + 0.08 * b + 0.95 * b, hw = 0.25 * b;
  return {{-0.5 * b, -reach_y}, {0.5 * b, -reach_y}, {0.5 * b, reach_y}, {-0.5 * b, reach_y},
          {-hw, -reach_y}, {hw, reach_y}};
}

/// A round number near `x` (1, 2, 2.5 or 5 times a power of ten).
double niceStep(double x) {
  if (!(x > 0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  const double m = x / p;
  const double nice = m < 1.5 ? 1 : m < 2.25 ? 2 : m < 3.5 ? 2.5 : m < 7.5 ? 5 : 10;
  return nice * p;
}

std::string lengthLabel(double metres) {
  char buf[32];
  if (metres < 0.01)
    std::snprintf(buf, sizeof buf, "%g mm", metres * 1000);
  else if (metres < 1.0)
    std::snprintf(buf, sizeof buf, "%g cm", metres * 100);
  else
    std::snprintf(buf, sizeof buf, "%g m", metres);
  return buf;
}

/// Builds every shape of the scene as triangles in pixel coordinates.
class SceneBuilder {
 public:
  SceneBuilder(const View& view, int w, int h) : view_(view), w_(w), h_(h) {
    scale_ = w / view.width_m;
    u_ = std::max(1.0, std::min(w, h) / 500.0);
  }
  Vector2d px(const Vector2d& p) const { return worldToPixel(view_, w_, h_, p); }
  std::vector<Vector2d> px(const std::vector<Vector2d>& pts) const {
    std::vector<Vector2d> out;
    out.reserve(pts.size());
    for (const auto& p : pts) {
      if (!p.allFinite()) continue;
      out.push_back(px(p));
    }
    return out;
  }
  double u() const { return u_; }
  double metres(double m) const { return m * scale_; }

  void grid(Mesh& mesh) const {
    const double step = niceStep(90.0 / scale_);
    const Vector2d lo = pixelToWorld(view_, w_, h_, Vector2d(0, h_)), hi = pixelToWorld(view_, w_, h_, Vector2d(w_, 0));
    const auto line = rgba(kGridColour), axis = rgba(mix(kGridColour, 0xFFFFFFFF, 0.06));
    for (double x = std::ceil(lo.x() / step) * step; x <= hi.x(); x += step) {
      const bool zero = std::abs(x) < 1e-9 * step;
      const double xp = std::round(px(Vector2d(x, 0)).x()) + 0.5;
      mesh.segment({xp, 0}, {xp, double(h_)}, zero ? 1.6 : 1.0, zero ? axis : line);
    }
    for (double y = std::ceil(lo.y() / step) * step; y <= hi.y(); y += step) {
      const bool zero = std::abs(y) < 1e-9 * step;
      const double yp = std::round(px(Vector2d(0, y)).y()) + 0.5;
      mesh.segment({0, yp}, {double(w_), yp}, zero ? 1.6 : 1.0, zero ? axis : line);
    }
  }

  void reach(Mesh& mesh, const Reach& r) const {
    const Vector2d c = px(r.centre);
    mesh.ring(c, metres(r.r_min), metres(r.r_max), rgba(Palette::reach, 0.8f));
    const auto edge = rgba(mix(Palette::reach, 0xFFFFFFFF, 0.12));
    const double lw = 1.0 * u_;
    if (r.r_min > 0) mesh.ring(c, metres(r.r_min) - 0.5 * lw, metres(r.r_min) + 0.5 * lw, edge);
    mesh.ring(c, metres(r.r_max) - 0.5 * lw, metres(r.r_max) + 0.5 * lw, edge);
    // The system's centre of mass, which the annulus is about.
    const double a = 5 * u_;
    mesh.segment(c - Vector2d(a, 0), c + Vector2d(a, 0), 1.2 * u_, edge);
    mesh.segment(c - Vector2d(0, a), c + Vector2d(0, a), 1.2 * u_, edge);
  }

  void obstacle(Mesh& mesh, const Obstacle& o) const {
    const Vector2d c = px(o.centre);
    const double r = std::max(metres(o.radius), 2.0);
    mesh.disc(c, r, rgba(Palette::obstacle));
    const double rim = std::min(1.6 * u_, 0.3 * r);
    mesh.ring(c, r - rim, r, rgba(mix(Palette::obstacle, 0xFFFFFFFF, 0.3)));
  }

  void satellite(Mesh& mesh, const SystemParams& sys, const Kinematics& k) const {
    const double b = bodySide(sys), th = k.base_angle;
    const Vector2d o = k.base;
    auto P = [&](double x, double y) { return px(o + rotate(Vector2d(x, y), th)); };
    auto box = [&](double x0, double y0, double x1, double y1) {
      return std::vector<Vector2d>{P(x0, y0), P(x1, y0), P(x1, y1), P(x0, y1)};
    };
    // Solar panels on the faces at ±y of the body frame, each on a short boom.
    const double boom = 0.08 * b, plen = 0.95 * b, pw = 0.25 * b;
    const auto frame = rgba(mix(Palette::panel, 0xFFFFFFFF, 0.35));
    const auto cells = rgba(mix(Palette::panel, 0x000000FF, 0.35));
    const auto boomCol = rgba(mix(Palette::satellite, 0x000000FF, 0.3));
    for (int side : {-1, 1}) {
      const double y0 = side * 0.5 * b, y1 = side * (0.5 * b + boom), y2 = side * (0.5 * b + boom + plen);
      mesh.segment(P(0, y0), P(0, y1 + side * 0.5 * u_ / scale_), std::max(2.0 * u_, metres(0.05 * b)), boomCol);
      mesh.convex(box(-pw, y1, pw, y2), frame);
      const double inset = std::max(1.2 * u_ / scale_, 0.015 * b);
      const double yi1 = y1 + side * inset, yi2 = y2 - side * inset;
      mesh.convex(box(-pw + inset, yi1, pw - inset, yi2), rgba(Palette::panel));
      // Cell grid: 2 columns, a row every ~pw/2.
      const int rows = std::max(2, static_cast<int>(std::round(plen / (0.5 * pw))));
      const double lw = std::max(0.8, 0.8 * u_);
      if (metres(pw) > 12) {
        mesh.segment(P(0, yi1), P(0, yi2), lw, cells);
        for (int i = 1; i < rows; ++i) {
          const double y = yi1 + (yi2 - yi1) * i / rows;
          mesh.segment(P(-pw + inset, y), P(pw - inset, y), lw, cells);
        }
      }
    }
    // Body: an outline, the face, a darker inset and the centre-of-mass symbol.
    const double edge = std::max(1.5 * u_ / scale_, 0.02 * b);
    mesh.convex(box(-0.5 * b, -0.5 * b, 0.5 * b, 0.5 * b), rgba(mix(Palette::satellite, 0x000000FF, 0.45)));
    mesh.convex(box(-0.5 * b + edge, -0.5 * b + edge, 0.5 * b - edge, 0.5 * b - edge), rgba(Palette::satellite));
    const double in = 0.16 * b;
    mesh.convex(box(-0.5 * b + in, -0.5 * b + in, 0.5 * b - in, 0.5 * b - in),
                rgba(mix(Palette::satellite, 0x000000FF, 0.12)));
    // Mount flange where the first joint sits.
    const Vector2d m = sys.satellite.mount;
    if (m.norm() > 1e-6) {
      const Vector2d dir = m.normalized(), nrm(-dir.y(), dir.x());
      const double fl = 0.09 * b, fw = 0.06 * b;
      auto F = [&](double a, double c) { Vector2d v = m + dir * a + nrm * c; return P(v.x(), v.y()); };
      mesh.convex({F(-fw, -fl), F(0, -fl), F(0, fl), F(-fw, fl)}, rgba(mix(Palette::satellite, 0x000000FF, 0.35)));
    }
    const double rc = std::max(3.0 * u_, metres(0.06 * b));
    const Vector2d c = px(o);
    mesh.disc(c, rc, rgba(0x30343CFF));
    mesh.disc(c, rc - std::max(1.0, 0.2 * rc), rgba(0xF4F5F7FF));
    // Two opposite dark quarters, turning with the body.
    for (int q : {0, 2}) {
      const double a0 = th + q * M_PI / 2;
      const int n = 8;
      for (int i = 0; i < n; ++i) {
        const double t0 = a0 + M_PI / 2 * i / n, t1 = a0 + M_PI / 2 * (i + 1) / n;
        const double rr = rc - std::max(1.0, 0.2 * rc);
        // pixel y is down: mirror the angle.
        mesh.triangle(c, c + rr * Vector2d(std::cos(t0), -std::sin(t0)), c + rr * Vector2d(std::cos(t1), -std::sin(t1)),
                      rgba(0x30343CFF));
      }
    }
  }

  double linkWidth(const SystemParams& sys) const {
    const double len = armLength(sys);
    // Physical width, but never so wide in a zoomed view that the arm hides the paths.
    const double cap = 0.035 * std::min(w_, h_);
    return std::max(3.0 * u_, std::min(cap, metres(std::clamp(0.04 * len, 0.01, 0.2))));
  }

  void arm(Mesh& mesh, const SystemParams& sys, const Kinematics& k) const {
    const int n = sys.joints();
    if (n == 0) return;
    const double w = linkWidth(sys), o = std::max(1.0, 0.12 * w);
    std::vector<Vector2d> pts;
    for (int i = 0; i < n; ++i) pts.push_back(px(k.joints[i]));
    pts.push_back(px(k.ee));
    const auto outline = rgba(mix(Palette::link, 0x000000FF, 0.5));
    for (int i = 0; i < n; ++i) {
      mesh.polyline({pts[i], pts[i + 1]}, w + 2 * o, outline);
    }
    for (int i = 0; i < n; ++i) mesh.polyline({pts[i], pts[i + 1]}, w, rgba(Palette::link));
    // Joints: white discs with a dark rim and hub.
    const double rj = 0.62 * w;
    for (int i = 0; i < n; ++i) {
      mesh.disc(pts[i], rj + o, rgba(0x20242CFF));
      mesh.disc(pts[i], rj, rgba(Palette::joint));
      mesh.disc(pts[i], std::max(1.0, 0.3 * rj), rgba(0x5A606CFF));
    }
    // End effector: a red disc and a ring around it.
    const double re = std::max(2.5 * u_, 0.55 * w);
    mesh.disc(pts[n], re + o, rgba(0x20242CFF));
    mesh.disc(pts[n], re, rgba(Palette::end_effector));
    mesh.ring(pts[n], re + 2.2 * o + 1.5 * u_, re + 2.2 * o + 3.0 * u_, rgba(Palette::end_effector));
  }

  /// Scale bar at the bottom left; returns the point its label's bottom centre goes (pixels)
  /// and the label.
  std::pair<Vector2d, std::string> scaleBar(Mesh& mesh) const {
    const double len = niceStep(0.18 * w_ / scale_);
    const double lp = len * scale_;
    const double m = 12 * u_;
    const Vector2d a(m, h_ - m), b(m + lp, h_ - m);
    const auto col = rgba(0xC8CED8FF);
    const double lw = 2.0 * u_, tick = 5 * u_;
    mesh.segment(a, b, lw, col);
    mesh.segment(a + Vector2d(0, 0.5 * lw), a - Vector2d(0, tick), lw, col);
    mesh.segment(b + Vector2d(0, 0.5 * lw), b - Vector2d(0, tick), lw, col);
    return {Vector2d(a.x() + 0.5 * lp, a.y() - tick - 3 * u_), lengthLabel(len)};
  }

 private:
  View view_;
  int w_, h_;
  double scale_, u_;
};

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
  GLuint msFbo = 0, msColour = 0, fbo = 0, colour = 0;
  GLint sizeLoc = -1;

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
    GLuint vs = compile(gl, GL_VERTEX_SHADER, kVertexShader), fs = compile(gl, GL_FRAGMENT_SHADER, kFragmentShader);
    program = gl.CreateProgram();
    gl.AttachShader(program, vs);
    gl.AttachShader(program, fs);
    gl.LinkProgram(program);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = 0;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) throw std::runtime_error("shader program link failed");
    sizeLoc = gl.GetUniformLocation(program, "size");

    gl.GenVertexArrays(1, &vao);
    gl.BindVertexArray(vao);
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.EnableVertexAttribArray(0);
    gl.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, 6 * sizeof(float), nullptr);
    gl.EnableVertexAttribArray(1);
    gl.VertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, 6 * sizeof(float), reinterpret_cast<void*>(2 * sizeof(float)));

    GLint maxSamples = 0;
    gl.GetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    samples = std::clamp(maxSamples, 0, 8);

    gl.GenRenderbuffers(1, &colour);
    gl.BindRenderbuffer(GL_RENDERBUFFER, colour);
    gl.RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl.GenFramebuffers(1, &fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, colour);
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("off-screen framebuffer incomplete");
    if (samples > 1) {
      gl.GenRenderbuffers(1, &msColour);
      gl.BindRenderbuffer(GL_RENDERBUFFER, msColour);
      gl.RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
      gl.GenFramebuffers(1, &msFbo);
      gl.BindFramebuffer(GL_FRAMEBUFFER, msFbo);
      gl.FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msColour);
      if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        // Fall back to no multisampling rather than failing.
        gl.DeleteFramebuffers(1, &msFbo);
        gl.DeleteRenderbuffers(1, &msColour);
        msFbo = msColour = 0;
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
      if (vbo) gl.DeleteBuffers(1, &vbo);
      if (vao) gl.DeleteVertexArrays(1, &vao);
      if (program) gl.DeleteProgram(program);
    }
    OSMesaDestroyContext(ctx);
  }

  Image draw(const Mesh& mesh, std::uint32_t background) {
    makeCurrent();
    gl.BindFramebuffer(GL_FRAMEBUFFER, msFbo ? msFbo : fbo);
    gl.Viewport(0, 0, w, h);
    const auto bg = rgba(background);
    gl.ClearColor(bg.r, bg.g, bg.b, 1.0f);
    gl.Clear(GL_COLOR_BUFFER_BIT);
    gl.Enable(GL_BLEND);
    gl.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    gl.Disable(GL_DEPTH_TEST);
    gl.Disable(GL_CULL_FACE);
    gl.UseProgram(program);
    gl.Uniform2f(sizeLoc, static_cast<float>(w), static_cast<float>(h));
    gl.BindVertexArray(vao);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(mesh.data().size() * sizeof(float)), mesh.data().data(),
                 GL_STREAM_DRAW);
    gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(mesh.vertices()));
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

/// The decorations' text and boxes, drawn over the rendered pixels with QPainter: the scale
/// bar's label centred above `bar.first`, the caption at the top left and the legend at the
/// top right. `ts` scales the text (1: about 7-pixel capitals).
void drawOverlay(Image& im, const Decorations& deco, const std::pair<Vector2d, std::string>& bar, double u, int ts) {
  if (!deco.scale_bar && deco.caption.empty() && deco.legend.empty()) return;
  detail::ensureGuiApplication();
  // The rendered image is opaque, so its pixels are the same premultiplied or not.
  QImage q(im.rgba.data(), im.width, im.height, im.width * 4, QImage::Format_RGBA8888_Premultiplied);
  q.setDotsPerMeterX(2835);  // 72 dpi: a font's point size is its size in pixels
  q.setDotsPerMeterY(2835);
  QPainter p(&q);
  p.setRenderHint(QPainter::Antialiasing);
  p.setRenderHint(QPainter::TextAntialiasing);
  const QFont font = detail::documentFont(10.0 * ts);
  const QFontMetricsF fm(font, &q);
  p.setFont(font);
  auto colour = [](std::uint32_t c) { return QColor((c >> 24) & 0xFF, (c >> 16) & 0xFF, (c >> 8) & 0xFF, c & 0xFF); };
  const double cap = fm.capHeight(), pad = std::round(8 * u), boxPad = 3 * ts;
  const QColor text = colour(0xE6E9EFFF), shade = colour(0x000000A0);
  if (deco.scale_bar) {
    const QString label = QString::fromStdString(bar.second);
    p.setPen(colour(0xC8CED8FF));
    p.drawText(QPointF(bar.first.x() - 0.5 * fm.horizontalAdvance(label), bar.first.y()), label);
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
  const SystemParams& sys = content.system;
  if (content.q.size() != sys.dofs())
    throw std::invalid_argument("render: q has the wrong size: expected " + std::to_string(sys.dofs()) + ", got " +
                                std::to_string(content.q.size()));
  if (!(view.width_m > 0) || !std::isfinite(view.width_m) || !view.centre.allFinite())
    throw std::invalid_argument("render: the view needs a positive width and a finite centre");
  const int w = impl_->w, h = impl_->h;
  SceneBuilder sb(view, w, h);
  const double u = sb.u();
  const int ts = deco.text_scale > 0 ? deco.text_scale : std::max(1, static_cast<int>(std::lround(std::min(w, h) / 380.0)));
  Mesh mesh;
  if (deco.grid) sb.grid(mesh);
  if (content.reach) sb.reach(mesh, *content.reach);
  for (const auto& o : content.obstacles) sb.obstacle(mesh, o);
  if (content.reference.size() >= 2)
    mesh.dashed(sb.px(content.reference), 1.7 * u, 9 * u, 6 * u, rgba(Palette::reference));
  if (content.trace_overlay.size() >= 2) mesh.polyline(sb.px(content.trace_overlay), 2.2 * u, rgba(Palette::trace_overlay));
  if (content.trace.size() >= 2) mesh.polyline(sb.px(content.trace), 2.2 * u, rgba(Palette::trace));
  if (!content.predicted.empty()) {
    const auto pts = sb.px(content.predicted);
    mesh.polyline(pts, 1.6 * u, rgba(Palette::predicted));
    for (const auto& p : pts) mesh.disc(p, 2.2 * u, rgba(Palette::predicted));
  }
  const Kinematics k = kinematics(sys, content.q);
  sb.satellite(mesh, sys, k);
  sb.arm(mesh, sys, k);
  std::pair<Vector2d, std::string> bar;
  if (deco.scale_bar) bar = sb.scaleBar(mesh);

  Image im = impl_->draw(mesh, Palette::background);

  drawOverlay(im, deco, bar, u, ts);
  return im;
}

View fitView(const SceneContent& content, int width_px, int height_px) {
  if (width_px <= 0 || height_px <= 0) throw InputError("fitView: the image size must be positive");
  const SystemParams& sys = content.system;
  Vector2d lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  Vector2d hi = -lo;
  auto add = [&](const Vector2d& p) {
    if (!p.allFinite()) return;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  };
  auto addCircle = [&](const Vector2d& c, double r) {
    add(c - Vector2d(r, r));
    add(c + Vector2d(r, r));
  };
  if (content.q.size() == sys.dofs()) {
    const Kinematics k = kinematics(sys, content.q);
    for (const auto& c : satelliteOutline(sys)) add(k.base + rotate(c, k.base_angle));
    for (const auto& j : k.joints) add(j);
    add(k.ee);
    if (!content.reach && !k.joints.empty()) addCircle(k.joints.front(), armLength(sys));
  }
  if (content.reach) addCircle(content.reach->centre, content.reach->r_max);
  for (const auto* path : {&content.trace, &content.reference, &content.predicted, &content.trace_overlay})
    for (const auto& p : *path) add(p);
  for (const auto& o : content.obstacles) addCircle(o.centre, o.radius);
  View v;
  if (!(hi.x() >= lo.x())) return v;
  const double aspect = static_cast<double>(width_px) / height_px;
  const Vector2d size = hi - lo;
  const double width = std::max({size.x(), size.y() * aspect, 0.2}) * 1.12;
  v.centre = 0.5 * (lo + hi);
  v.width_m = width;
  return v;
}

}  // namespace spacearm::render
