"""GLSL for the gl backend: the same equations as engine/backends/soft/shading.py.

Positions arrive relative to the camera (the model matrices are made camera-relative in float64
before the float32 upload), so the eye is at the origin in these shaders and lights are given
relative to it too.  Normals use the cofactor matrix (finite for singular models).  The
shaded program is built per (light kinds, textured, gouraud, shared, ids, specular).  Each
light's kind is a constant, so its branches fold away when compiling (llvmpipe runs both sides
of a branch for every pixel); ``specular`` 0 leaves out the highlight and its pow when no
material of the batch shines: 10-15 % of the frame of a hundred matte spheres.  Phong lights
each fragment, Gouraud each vertex (with the same function) and interpolates the colours.
``shared``: every instance of the batch has one material, given as uniforms, instead of 13
per-instance attributes fetched for each vertex and passed on as flat varyings (llvmpipe: a
fifth of the frame of a thousand spheres).  ``ids``: the entity id is fetched, passed on and written to a
second target only in the programs that draw the id target (read_ids), 5-10 % of a frame of a
thousand spheres.
"""

#: The lighting of engine/backends/soft/shading.py ``light_terms``, shared by the fragment
#: shader (Phong) and the vertex shader (Gouraud).
_LIGHTING = """
#if NUM_LIGHTS > 0
const int light_kind[NUM_LIGHTS] = int[](LIGHT_KINDS);  // 0 directional, 1 point, 2 spot
uniform vec3 light_position[NUM_LIGHTS];   // relative to the camera
uniform vec3 light_direction[NUM_LIGHTS];  // unit; towards the light for directional
uniform float light_cos_cutoff[NUM_LIGHTS];
#endif
vec3 unit(vec3 v) { float l = length(v); return l > 0.0 ? v / l : vec3(0.0); }
// (Ka + Ke + sum D) into lit and sum S into spec, at p (relative to the eye) with normal nrm
void light_terms(vec3 p, vec3 nrm, vec3 kd, vec3 ka, vec3 ks, vec3 ke, float shininess,
                 out vec3 lit, out vec3 spec) {
    vec3 lambert = vec3(0.0);
    spec = vec3(0.0);
#if NUM_LIGHTS > 0
    vec3 n = unit(nrm);
    vec3 v = unit(-p);
    for (int i = 0; i < NUM_LIGHTS; ++i) {
        vec3 l = light_kind[i] == 0 ? light_direction[i] : unit(light_position[i] - p);
        float ndl = dot(n, l);
        bool on = ndl > 0.0;
        if (light_kind[i] == 2) on = on && dot(l, -light_direction[i]) > light_cos_cutoff[i];
        if (on) {
            lambert += vec3(ndl);
  #if SPECULAR
            if (shininess > 0.0) {
                vec3 r = 2.0 * ndl * n - l;
                spec += ks * pow(max(dot(v, r), 0.0), shininess);
            }
  #endif
        }
    }
#endif
    lit = ka + ke + kd * lambert;
}
"""

_SHADED_HEADER = """
#version 330
#define NUM_LIGHTS %(lights)d
#define LIGHT_KINDS %(kinds)s
#define TEXTURED %(textured)d
#define GOURAUD %(gouraud)d
#define SHARED %(shared)d
#define IDS %(ids)d
#define SPECULAR %(specular)d
#if SHARED
uniform vec3 k_diffuse; uniform vec3 k_ambient; uniform vec3 k_specular; uniform vec3 k_emissive;
uniform float k_shininess;
#endif
"""

SHADED_VERTEX = _SHADED_HEADER + _LIGHTING + """
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec4 m_col0; in vec4 m_col1; in vec4 m_col2; in vec4 m_col3;   // model, camera-relative
in vec3 n_col0; in vec3 n_col1; in vec3 n_col2;                   // cofactor of the 3x3
#if !SHARED
in vec3 k_diffuse; in vec3 k_ambient; in vec3 k_specular; in vec3 k_emissive;
in float k_shininess;
#endif
#if IDS
in uint entity;
flat out uint v_entity;
#endif
uniform mat4 view_projection;   // camera-relative: the view's rotation only
out vec2 v_uv;
#if GOURAUD
out vec3 v_lit; out vec3 v_spec;   // clamped apart (GL_SEPARATE_SPECULAR_COLOR's way)
#else
out vec3 v_pos; out vec3 v_normal;
  #if !SHARED
flat out vec3 v_kd; flat out vec3 v_ka; flat out vec3 v_ks; flat out vec3 v_ke;
flat out float v_shininess;
  #endif
#endif
void main() {
    mat4 model = mat4(m_col0, m_col1, m_col2, m_col3);
    vec4 world = model * vec4(in_position, 1.0);
    gl_Position = view_projection * world;
    vec3 normal = mat3(n_col0, n_col1, n_col2) * in_normal;
    v_uv = in_uv;
#if IDS
    v_entity = entity;
#endif
#if GOURAUD
    vec3 lit, spec;
    light_terms(world.xyz, normal, k_diffuse, k_ambient, k_specular, k_emissive, k_shininess,
                lit, spec);
    v_lit = clamp(lit, 0.0, 1.0);
    v_spec = clamp(spec, 0.0, 1.0);
#else
    v_pos = world.xyz;
    v_normal = normal;
  #if !SHARED
    v_kd = k_diffuse; v_ka = k_ambient; v_ks = k_specular; v_ke = k_emissive;
    v_shininess = k_shininess;
  #endif
#endif
}
"""

SHADED_FRAGMENT = _SHADED_HEADER + _LIGHTING + """
in vec2 v_uv;
#if IDS
flat in uint v_entity;
layout(location = 1) out uint out_entity;
#endif
#if GOURAUD
in vec3 v_lit; in vec3 v_spec;
#else
in vec3 v_pos; in vec3 v_normal;
  #if SHARED
    #define v_kd k_diffuse
    #define v_ka k_ambient
    #define v_ks k_specular
    #define v_ke k_emissive
    #define v_shininess k_shininess
  #else
flat in vec3 v_kd; flat in vec3 v_ka; flat in vec3 v_ks; flat in vec3 v_ke;
flat in float v_shininess;
  #endif
#endif
uniform sampler2D tex;
layout(location = 0) out vec4 out_color;
void main() {
    vec3 lit, spec;
#if GOURAUD
    lit = v_lit; spec = v_spec;
#else
    light_terms(v_pos, v_normal, v_kd, v_ka, v_ks, v_ke, v_shininess, lit, spec);
#endif
#if TEXTURED
    vec3 color = texture(tex, v_uv).rgb * lit + spec;
#else
    vec3 color = lit + spec;
#endif
    out_color = vec4(color, 1.0);
#if IDS
    out_entity = v_entity;
#endif
}
"""

WIRE_VERTEX = """
#version 330
in vec3 in_position;
in vec4 m_col0; in vec4 m_col1; in vec4 m_col2; in vec4 m_col3;
in uint entity;
uniform mat4 view_projection;
flat out uint v_entity;
void main() {
    gl_Position = view_projection * (mat4(m_col0, m_col1, m_col2, m_col3) * vec4(in_position, 1.0));
    v_entity = entity;
}
"""

WIRE_FRAGMENT = """
#version 330
flat in uint v_entity;
layout(location = 0) out vec4 out_color;
layout(location = 1) out uint out_entity;
void main() { out_color = vec4(1.0); out_entity = v_entity; }
"""

LINE_VERTEX = """
#version 330
in vec3 in_position;   // camera-relative
in vec3 in_color;
uniform mat4 view_projection;
out vec3 v_color;
void main() { gl_Position = view_projection * vec4(in_position, 1.0); v_color = in_color; }
"""

LINE_FRAGMENT = """
#version 330
in vec3 v_color;
layout(location = 0) out vec4 out_color;
void main() { out_color = vec4(v_color, 1.0); }
"""

BOUNDS_VERTEX = """
#version 330
in vec3 in_unit;      // a point of the three unit great circles (one set for all spheres)
in vec4 in_sphere;    // per instance: centre - eye (camera-relative), radius
uniform mat4 view_projection;
void main() { gl_Position = view_projection * vec4(in_sphere.xyz + in_sphere.w * in_unit, 1.0); }
"""

BOUNDS_FRAGMENT = """
#version 330
uniform vec3 color;
layout(location = 0) out vec4 out_color;
void main() { out_color = vec4(color, 1.0); }
"""

#: the last frame's colour onto a window's screen (GLBackend.present): a quad over the view,
#: its texture read NEAREST at the pixels' centres, texel for pixel
PRESENT_VERTEX = """
#version 330
in vec2 in_corner;   // -1 or 1 each
out vec2 v_uv;
void main() { v_uv = in_corner * 0.5 + 0.5; gl_Position = vec4(in_corner, 0.0, 1.0); }
"""

PRESENT_FRAGMENT = """
#version 330
uniform sampler2D image;
in vec2 v_uv;
layout(location = 0) out vec4 out_color;
void main() { out_color = texture(image, v_uv); }
"""
