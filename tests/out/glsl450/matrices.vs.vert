#version 450

struct V {
    vec3 pos;
    vec3 n;
};

struct F {
    vec4 position;
    vec3 n;
    float d;
};

layout(std140, set = 0, binding = 0) uniform Xf {
    mat4 model;
    mat4 view;
    mat3 normal_m;
    mat2 spin;
} xf;

layout(location = 0) in vec3 pos;
layout(location = 1) in vec3 n;
layout(location = 0) out vec3 v_n;
layout(location = 1) out float v_d;

F vs(V a) {
    mat4 mv = xf.view * xf.model;
    mv *= mat4(vec4(2.0, 0.0, 0.0, 0.0), vec4(0.0, 2.0, 0.0, 0.0), vec4(0.0, 0.0, 2.0, 0.0), vec4(0.0, 0.0, 0.0, 2.0));
    vec4 p = mv * vec4(a.pos, 1.0);
    vec2 q = xf.spin * p.xy;
    mat3 t = transpose(xf.normal_m) * 0.5;
    return F(vec4(q, p.z, p.w), t * a.n + mv[3].xyz, determinant(xf.normal_m));
}

void main() {
    F result = vs(V(pos, n));
    gl_Position = result.position;
    v_n = result.n;
    v_d = result.d;
    gl_Position = vec4(gl_Position.x, -gl_Position.y, (gl_Position.z + gl_Position.w) * 0.5, gl_Position.w);
}
