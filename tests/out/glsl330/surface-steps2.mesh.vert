#version 330 core

struct Mesh {
    vec3 pos;
    vec2 uv;
    int id;
};

struct V2F {
    vec4 position;
    vec2 uv;
    int id;
    vec3 normal;
};

layout(std140) uniform Params {
    float time;
    mat2 rot;
    mat3 basis;
    bool enabled;
    int count;
    vec3 tint;
} params;

layout(location = 0) in vec3 pos;
layout(location = 1) in vec2 uv;
layout(location = 2) in int id;
out vec2 v_uv;
flat out int v_id;
out vec3 v_normal;

V2F mesh(Mesh m) {
    vec2 xy = params.rot * m.pos.xy;
    return V2F(vec4(xy, m.pos.z, 1.0), m.uv, m.id, params.basis * vec3(0.0, 0.0, 1.0));
}

void main() {
    V2F result = mesh(Mesh(pos, uv, id));
    gl_Position = result.position;
    v_uv = result.uv;
    v_id = result.id;
    v_normal = result.normal;
}
