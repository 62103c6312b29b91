// The OpenGL backend: a headless OpenGL 4.5 core context through EGL
// (surfaceless; Mesa's llvmpipe where there is no GPU), the reference
// shaders of runtime/shaders (embedded at build time), one light pass and
// one shading pass into float render targets, read back.
#define GL_GLEXT_PROTOTYPES 1
#include "render_internal.hpp"

#include "lucent/baker/error.hpp"
#include "lucent/packed.hpp"

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <algorithm>
#include <chrono>
#include <initializer_list>
#include <cmath>
#include <cstring>
#include <string>

namespace lucent {
namespace {

#include "lucent_shaders.inc"  // shader_common, shader_light_vert, ... (baker/CMakeLists.txt)

[[noreturn]] void gl_unsupported(const std::string& what) {
    throw Error(Status::unsupported, "OpenGL backend: " + what + " (try --backend cpu)");
}

// One EGL display and context, made current for the object's life. Under
// AddressSanitizer, leak detection is off while it lives: Mesa keeps
// allocations (driver and JIT state) past eglTerminate, which are not
// lucent's to free.
class GlContext {
    // First member: constructed before the context, destroyed after it, also
    // when the constructor throws.
    struct LeakCheckPause {
#if defined(__SANITIZE_ADDRESS__)
        LeakCheckPause() { __lsan_disable(); }
        ~LeakCheckPause() { __lsan_enable(); }
#endif
    } pause_;

public:
    GlContext() {
        auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        display_ = get_platform_display ? get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr)
                                        : eglGetDisplay(EGL_DEFAULT_DISPLAY);
        EGLint major = 0, minor = 0;
        if (display_ == EGL_NO_DISPLAY || !eglInitialize(display_, &major, &minor)) gl_unsupported("no EGL display");
        if (!eglBindAPI(EGL_OPENGL_API)) gl_unsupported("EGL has no desktop OpenGL");
        const EGLint attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                     EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
        context_ = eglCreateContext(display_, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attributes);
        if (context_ == EGL_NO_CONTEXT) gl_unsupported("no OpenGL 4.5 core context");
        if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_)) gl_unsupported("cannot make the context current");
    }
    ~GlContext() {
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(display_, context_);
        eglTerminate(display_);
    }
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

private:
    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

const char* const preamble = "#version 450 core\n";

GLuint compile(GLenum type, const std::string& body) {
    const std::string source = std::string(preamble) + shader_common + body;
    const GLuint s = glCreateShader(type);
    const char* text = source.c_str();
    glShaderSource(s, 1, &text, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[4096] = {0};
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        throw Error(Status::runtime, std::string("OpenGL backend: shader does not compile: ") + log);
    }
    return s;
}

GLuint program(const std::string& vert, const std::string& frag) {
    const GLuint p = glCreateProgram();
    const GLuint v = compile(GL_VERTEX_SHADER, vert), f = compile(GL_FRAGMENT_SHADER, frag);
    glAttachShader(p, v);
    glAttachShader(p, f);
    glBindAttribLocation(p, 0, "aPosition");
    glBindAttribLocation(p, 1, "aNormal");
    glBindAttribLocation(p, 2, "aCell");
    glLinkProgram(p);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[4096] = {0};
        glGetProgramInfoLog(p, sizeof log, nullptr, log);
        throw Error(Status::runtime, std::string("OpenGL backend: shaders do not link: ") + log);
    }
    glDeleteShader(v);
    glDeleteShader(f);
    return p;
}

GLint at(GLuint p, const char* name) { return glGetUniformLocation(p, name); }

// Integer textures are incomplete (texelFetch reads 0) under the default
// mipmapped, linear minification filter: every texture here is fetched
// texel by texel.
void nearest(GLenum target) {
    glTexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
}

// Per-table textures: the packed LUT (2D array, four channels per texel),
// the cell points, the 3D cell-ID grid.
struct TableTextures {
    GLuint lut = 0, points = 0, grid = 0;
    int lut_width = 1, layers_per_group = 1, points_width = 1;
};

TableTextures upload_table(const RenderTable& table) {
    TableTextures t;
    const Lut& lut = table.lut;
    const uint64_t count = packed_count(lut.cell_count());
    // Layers of W x W texels, four channels per texel, in groups of layers
    // (packed.hpp); W at most 2048 (what GLES and WebGL2 guarantee).
    const PackedTextureLayout layout = packed_texture_layout(lut.cell_count(), lut.channel_count());
    t.lut_width = int(layout.width);
    const uint64_t per_layer = uint64_t(t.lut_width) * uint64_t(t.lut_width);
    t.layers_per_group = int(layout.layers_per_group);
    const uint32_t groups = layout.groups;
    const bool wide = lut.bits() == 16;
    const size_t bytes = wide ? 2 : 1;
    GLint max_layers = 0;
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
    if (int64_t(t.layers_per_group) * groups > max_layers)
        gl_unsupported("the table needs " + std::to_string(int64_t(t.layers_per_group) * groups) +
                       " texture layers, this GL offers " + std::to_string(max_layers));
    glGenTextures(1, &t.lut);
    glBindTexture(GL_TEXTURE_2D_ARRAY, t.lut);
    glTexStorage3D(GL_TEXTURE_2D_ARRAY, 1, wide ? GL_RGBA16UI : GL_RGBA8UI, t.lut_width, t.lut_width,
                   t.layers_per_group * int(groups));
    nearest(GL_TEXTURE_2D_ARRAY);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    std::vector<uint8_t> layer(size_t(per_layer) * 4 * bytes);
    for (uint32_t g = 0; g < groups; ++g)
        for (int l = 0; l < t.layers_per_group; ++l) {
            const uint64_t first = uint64_t(l) * per_layer, n = std::min(per_layer, count - first);
            std::fill(layer.begin(), layer.end(), 0);
            for (uint32_t m = 0; m < 4 && g * 4 + m < lut.channel_count(); ++m) {
                const uint8_t* codes = static_cast<const uint8_t*>(lut.codes(g * 4 + m)) + first * bytes;
                for (uint64_t k = 0; k < n; ++k) std::memcpy(&layer[size_t((k * 4 + m) * bytes)], codes + k * bytes, bytes);
            }
            glTexSubImage3D(GL_TEXTURE_2D_ARRAY, 0, 0, 0, int(g) * t.layers_per_group + l, t.lut_width, t.lut_width, 1,
                            GL_RGBA_INTEGER, wide ? GL_UNSIGNED_SHORT : GL_UNSIGNED_BYTE, layer.data());
        }
    // Cell points, RGBA32F.
    const uint32_t m = lut.cell_count();
    t.points_width = int(std::min<uint32_t>(1024, std::max<uint32_t>(1, m)));
    const int rows = int((m + uint32_t(t.points_width) - 1) / uint32_t(t.points_width));
    std::vector<float> points(size_t(t.points_width) * size_t(rows) * 4, 0.0f);
    for (uint32_t i = 0; i < m; ++i)
        for (int a = 0; a < 3; ++a) points[size_t(i) * 4 + size_t(a)] = float(lut.cells()[i].point[size_t(a)]);
    glGenTextures(1, &t.points);
    glBindTexture(GL_TEXTURE_2D, t.points);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_RGBA32F, t.points_width, rows);
    nearest(GL_TEXTURE_2D);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, t.points_width, rows, GL_RGBA, GL_FLOAT, points.data());
    // Cell ID + 1 per voxel.
    const auto& d = lut.grid().dims;
    std::vector<uint32_t> grid(size_t(d[0]) * d[1] * d[2], 0);
    for (uint32_t i = 0; i < m; ++i) {
        const auto& v = lut.cells()[i].voxel;
        grid[(size_t(v[2]) * d[1] + v[1]) * d[0] + v[0]] = i + 1;
    }
    glGenTextures(1, &t.grid);
    glBindTexture(GL_TEXTURE_3D, t.grid);
    glTexStorage3D(GL_TEXTURE_3D, 1, GL_R32UI, int(d[0]), int(d[1]), int(d[2]));
    nearest(GL_TEXTURE_3D);
    glTexSubImage3D(GL_TEXTURE_3D, 0, 0, 0, 0, int(d[0]), int(d[1]), int(d[2]), GL_RED_INTEGER, GL_UNSIGNED_INT, grid.data());
    return t;
}

struct PrimitiveBuffers {
    GLuint vao = 0, buffers[4] = {0, 0, 0, 0};
    GLsizei count = 0;
};

PrimitiveBuffers upload_primitive(const RenderPrimitive& p) {
    PrimitiveBuffers b;
    glGenVertexArrays(1, &b.vao);
    glBindVertexArray(b.vao);
    glGenBuffers(4, b.buffers);
    glBindBuffer(GL_ARRAY_BUFFER, b.buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(p.positions.size() * 12), p.positions.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
    glEnableVertexAttribArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, b.buffers[1]);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(p.normals.size() * 12), p.normals.data(), GL_STATIC_DRAW);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 12, nullptr);
    glEnableVertexAttribArray(1);
    glBindBuffer(GL_ARRAY_BUFFER, b.buffers[2]);
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(p.cells.size() * 4), p.cells.data(), GL_STATIC_DRAW);
    glVertexAttribIPointer(2, 1, GL_UNSIGNED_INT, 4, nullptr);
    glEnableVertexAttribArray(2);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, b.buffers[3]);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(p.indices.size() * 4), p.indices.data(), GL_STATIC_DRAW);
    b.count = GLsizei(p.indices.size());
    return b;
}

std::array<float, 16> model_matrix(const Mat4& m) {
    std::array<float, 16> out{};
    for (size_t i = 0; i < 16; ++i) out[i] = float(m[i]);
    return out;
}

void set_table_uniforms(GLuint p, const RenderTable& table, const TableTextures& tex) {
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D_ARRAY, tex.lut);
    glUniform1i(at(p, "uLut"), 0);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, tex.points);
    glUniform1i(at(p, "uCellPoints"), 1);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_3D, tex.grid);
    glUniform1i(at(p, "uCellGrid"), 2);
    glUniform1i(at(p, "uLutWidth"), tex.lut_width);
    glUniform1i(at(p, "uLayersPerGroup"), tex.layers_per_group);
    glUniform1i(at(p, "uPointsWidth"), tex.points_width);
    const uint32_t channels = table.lut.channel_count();
    glUniform1i(at(p, "uChannels"), GLint(channels));
    glUniform1i(at(p, "uCellCount"), GLint(table.lut.cell_count()));
    float scale[16] = {0}, sigma[48] = {0};
    for (uint32_t c = 0; c < channels && c < 16; ++c) {
        scale[c] = float(table.lut.scale(c));
        for (size_t k = 0; k < 3; ++k) sigma[c * 3 + k] = table.sigma[c][k];
    }
    glUniform1fv(at(p, "uScale"), 16, scale);
    glUniform3fv(at(p, "uSigma"), 16, sigma);
    const LutGrid& g = table.lut.grid();
    glUniform3f(at(p, "uGridOrigin"), float(g.origin[0]), float(g.origin[1]), float(g.origin[2]));
    glUniform1f(at(p, "uVoxelSize"), float(g.voxel_size));
    glUniform3i(at(p, "uGridDims"), GLint(g.dims[0]), GLint(g.dims[1]), GLint(g.dims[2]));
}

GLuint texture_2d(GLenum format, int w, int h) {
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexStorage2D(GL_TEXTURE_2D, 1, format, w, h);
    nearest(GL_TEXTURE_2D);
    return t;
}


// The GL state of one render: programs, the asset's textures and buffers,
// and the targets of both passes.
struct GlRender {
    GlContext context;
    ViewSetup s;
    GLuint light_program = 0, shade_program = 0;
    std::vector<TableTextures> tables;
    std::vector<PrimitiveBuffers> prims;
    GLuint light_cells = 0, light_depth = 0, light_fbo = 0, colour = 0, fbo = 0;
    int light_size = 0, width = 0, height = 0;

    GlRender(const RenderAsset& asset, const RenderView& view) : s(view_setup(asset, view)) {
        light_program = program(shader_light_vert, shader_light_frag);
        shade_program = program(shader_shade_vert, shader_shade_frag);
        for (const RenderTable& t : asset.tables) tables.push_back(upload_table(t));
        for (const RenderPrimitive& p : asset.primitives) prims.push_back(upload_primitive(p));
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        // The light pass: cell + 1 (R32UI) and depth (R32F).
        light_size = int(view.light_size);
        light_cells = texture_2d(GL_R32UI, light_size, light_size);
        light_depth = texture_2d(GL_R32F, light_size, light_size);
        light_fbo = framebuffer({light_cells, light_depth}, light_size, light_size);
        // The shading pass into RGBA32F.
        width = int(view.width);
        height = int(view.height);
        colour = texture_2d(GL_RGBA32F, width, height);
        fbo = framebuffer({colour}, width, height);
    }

    static GLuint framebuffer(std::initializer_list<GLuint> targets, int w, int h) {
        GLuint z = 0, f = 0;
        glGenRenderbuffers(1, &z);
        glBindRenderbuffer(GL_RENDERBUFFER, z);
        glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
        glGenFramebuffers(1, &f);
        glBindFramebuffer(GL_FRAMEBUFFER, f);
        std::vector<GLenum> attachments;
        for (GLuint t : targets) {
            const GLenum a = GLenum(GL_COLOR_ATTACHMENT0 + attachments.size());
            glFramebufferTexture2D(GL_FRAMEBUFFER, a, GL_TEXTURE_2D, t, 0);
            attachments.push_back(a);
        }
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, z);
        glDrawBuffers(GLsizei(attachments.size()), attachments.data());
        if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) gl_unsupported("a framebuffer is incomplete");
        return f;
    }

    // The light pass of one instance (only_instance >= 0) or of all.
    void light_pass(const RenderAsset& asset, bool draw, int only_instance) {
        glBindFramebuffer(GL_FRAMEBUFFER, light_fbo);
        glViewport(0, 0, light_size, light_size);
        const GLuint zero[4] = {0, 0, 0, 0};
        const GLfloat far_depth[4] = {2.0f * s.light_depth_scale, 0, 0, 0};
        glClearBufferuiv(GL_COLOR, 0, zero);
        glClearBufferfv(GL_COLOR, 1, far_depth);
        glClear(GL_DEPTH_BUFFER_BIT);
        if (!draw) return;
        glUseProgram(light_program);
        glUniformMatrix4fv(at(light_program, "uLightMatrix"), 1, GL_FALSE, s.light_matrix.data());
        glUniform1f(at(light_program, "uLightDepthScale"), s.light_depth_scale);
        for (size_t k = 0; k < asset.instances.size(); ++k) {
            if (only_instance >= 0 && size_t(only_instance) != k) continue;
            const RenderInstance& inst = asset.instances[k];
            const RenderPrimitive& p = asset.primitives[inst.primitive];
            set_table_uniforms(light_program, asset.tables[p.table], tables[p.table]);
            glUniformMatrix4fv(at(light_program, "uModel"), 1, GL_FALSE, model_matrix(inst.world).data());
            glBindVertexArray(prims[inst.primitive].vao);
            glDrawElements(GL_TRIANGLES, prims[inst.primitive].count, GL_UNSIGNED_INT, nullptr);
        }
    }

    void clear_shading() {
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        const GLfloat black[4] = {0, 0, 0, 1};
        glClearBufferfv(GL_COLOR, 0, black);
        glClear(GL_DEPTH_BUFFER_BIT);
    }

    // Draws one instance into the shading target, reading the light pass.
    void shade_instance(const RenderAsset& asset, RenderMethod method, const RenderInstance& inst) {
        glBindFramebuffer(GL_FRAMEBUFFER, fbo);
        glViewport(0, 0, width, height);
        glUseProgram(shade_program);
        glUniformMatrix4fv(at(shade_program, "uCamera"), 1, GL_FALSE, s.camera_matrix.data());
        glUniformMatrix4fv(at(shade_program, "uLightMatrix"), 1, GL_FALSE, s.light_matrix.data());
        glUniform3f(at(shade_program, "uLightDir"), s.light_dir[0], s.light_dir[1], s.light_dir[2]);
        glUniform1i(at(shade_program, "uMethod"), method == RenderMethod::lut            ? 0
                                                  : method == RenderMethod::tsm          ? 1
                                                  : method == RenderMethod::lut_fragment ? 2
                                                                                         : 3);
        glUniform1i(at(shade_program, "uLightSize"), light_size);
        glUniform1f(at(shade_program, "uLightDepthScale"), s.light_depth_scale);
        {
            const RenderPrimitive& p = asset.primitives[inst.primitive];
            set_table_uniforms(shade_program, asset.tables[p.table], tables[p.table]);
            glActiveTexture(GL_TEXTURE3);
            glBindTexture(GL_TEXTURE_2D, light_cells);
            glUniform1i(at(shade_program, "uLightCells"), 3);
            glActiveTexture(GL_TEXTURE4);
            glBindTexture(GL_TEXTURE_2D, light_depth);
            glUniform1i(at(shade_program, "uLightDepth"), 4);
            glUniformMatrix4fv(at(shade_program, "uModel"), 1, GL_FALSE, model_matrix(inst.world).data());
            glBindVertexArray(prims[inst.primitive].vao);
            glDrawElements(GL_TRIANGLES, prims[inst.primitive].count, GL_UNSIGNED_INT, nullptr);
        }
    }

    // One frame: per instance, its light pass (none for lambert) and its
    // shading. Each instance is lit on its own, as on the CPU backend.
    void frame(const RenderAsset& asset, RenderMethod method) {
        clear_shading();
        for (size_t k = 0; k < asset.instances.size(); ++k) {
            light_pass(asset, method != RenderMethod::lambert, int(k));
            shade_instance(asset, method, asset.instances[k]);
        }
    }
};

}  // namespace

LightPass light_pass_gl(const RenderAsset& asset, const RenderView& view) {
    GlRender gl(asset, view);
    gl.light_pass(asset, true, -1);
    LightPass out;
    out.size = view.light_size;
    const size_t n = size_t(out.size) * out.size;
    out.cell_plus_one.resize(n);
    out.depth.resize(n);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.light_fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, int(out.size), int(out.size), GL_RED_INTEGER, GL_UNSIGNED_INT, out.cell_plus_one.data());
    glReadBuffer(GL_COLOR_ATTACHMENT1);
    glReadPixels(0, 0, int(out.size), int(out.size), GL_RED, GL_FLOAT, out.depth.data());
    if (glGetError() != GL_NO_ERROR) throw Error(Status::runtime, "OpenGL backend: reading the light pass failed");
    return out;
}

Image render_gl(const RenderAsset& asset, const RenderView& view, RenderMethod method) {
    GlRender gl(asset, view);
    gl.frame(asset, method);
    const int w = gl.width, h = gl.height;
    std::vector<float> rgba(size_t(w) * size_t(h) * 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, gl.fbo);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, rgba.data());
    if (glGetError() != GL_NO_ERROR) throw Error(Status::runtime, "OpenGL backend: a GL call failed");
    Image image;
    image.width = view.width;
    image.height = view.height;
    image.rgb.resize(size_t(w) * size_t(h) * 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                image.rgb[(size_t(h - 1 - y) * size_t(w) + size_t(x)) * 3 + size_t(c)] = rgba[(size_t(y) * size_t(w) + size_t(x)) * 4 + size_t(c)];
    return image;
}

std::vector<double> gl_frame_seconds(const RenderAsset& asset, const RenderView& view, RenderMethod method, int frames) {
    if (method == RenderMethod::exact) throw Error(Status::unsupported, "exact has no GL frames");
    GlRender gl(asset, view);
    gl.frame(asset, method);  // warm-up: shader compilation, first uploads
    glFinish();
    std::vector<double> out;
    for (int f = 0; f < frames; ++f) {
        const auto start = std::chrono::steady_clock::now();
        gl.frame(asset, method);
        glFinish();
        out.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    return out;
}

}  // namespace lucent
