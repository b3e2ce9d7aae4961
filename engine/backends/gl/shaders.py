"""GLSL for the gl backend: the same equations as engine/backends/soft/shading.py.

Positions arrive relative to the camera (the model matrices are made camera-relative in float64
before the float32 upload), so the eye is at the origin in these shaders and lights are given
relative to it too.  Normals use the cofactor matrix (finite for singular models).
"""

SHADED_VERTEX = """
#version 330
in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec4 m_col0; in vec4 m_col1; in vec4 m_col2; in vec4 m_col3;   // model, camera-relative
in vec3 n_col0; in vec3 n_col1; in vec3 n_col2;                   // cofactor of the 3x3
in vec3 k_diffuse; in vec3 k_ambient; in vec3 k_specular; in vec3 k_emissive;
in float k_shininess;
in uint entity;
uniform mat4 view_projection;   // camera-relative: the view's rotation only
out vec3 v_pos; out vec3 v_normal; out vec2 v_uv;
flat out vec3 v_kd; flat out vec3 v_ka; flat out vec3 v_ks; flat out vec3 v_ke;
flat out float v_shininess; flat out uint v_entity;
void main() {
    mat4 model = mat4(m_col0, m_col1, m_col2, m_col3);
    vec4 world = model * vec4(in_position, 1.0);
    gl_Position = view_projection * world;
    v_pos = world.xyz;
    v_normal = mat3(n_col0, n_col1, n_col2) * in_normal;
    v_uv = in_uv;
    v_kd = k_diffuse; v_ka = k_ambient; v_ks = k_specular; v_ke = k_emissive;
    v_shininess = k_shininess; v_entity = entity;
}
"""

SHADED_FRAGMENT = """
#version 330
#define NUM_LIGHTS %(lights)d
#define TEXTURED %(textured)d
in vec3 v_pos; in vec3 v_normal; in vec2 v_uv;
flat in vec3 v_kd; flat in vec3 v_ka; flat in vec3 v_ks; flat in vec3 v_ke;
flat in float v_shininess; flat in uint v_entity;
#if NUM_LIGHTS > 0
uniform int light_kind[NUM_LIGHTS];        // 0 directional, 1 point, 2 spot
uniform vec3 light_position[NUM_LIGHTS];   // relative to the camera
uniform vec3 light_direction[NUM_LIGHTS];  // unit; towards the light for directional
uniform float light_cos_cutoff[NUM_LIGHTS];
#endif
uniform sampler2D tex;
layout(location = 0) out vec4 out_color;
layout(location = 1) out uint out_entity;
vec3 unit(vec3 v) { float l = length(v); return l > 0.0 ? v / l : vec3(0.0); }
void main() {
    vec3 base = v_ka + v_ke;
    vec3 lambert = vec3(0.0);
    vec3 specular = vec3(0.0);
#if NUM_LIGHTS > 0
    vec3 n = unit(v_normal);
    vec3 v = unit(-v_pos);
    for (int i = 0; i < NUM_LIGHTS; ++i) {
        vec3 l = light_kind[i] == 0 ? light_direction[i] : unit(light_position[i] - v_pos);
        float ndl = dot(n, l);
        bool on = ndl > 0.0;
        if (light_kind[i] == 2) on = on && dot(l, -light_direction[i]) > light_cos_cutoff[i];
        if (on) {
            lambert += vec3(ndl);
            if (v_shininess > 0.0) {
                vec3 r = 2.0 * ndl * n - l;
                specular += v_ks * pow(max(dot(v, r), 0.0), v_shininess);
            }
        }
    }
#endif
    vec3 diffuse = v_kd * lambert;
#if TEXTURED
    vec3 color = texture(tex, v_uv).rgb * (base + diffuse) + specular;
#else
    vec3 color = base + diffuse + specular;
#endif
    out_color = vec4(color, 1.0);
    out_entity = v_entity;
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
