#version 450

struct Quad {
    vec2 pos;
};

struct V2F {
    vec4 position;
    vec2 uv;
};

layout(location = 0) in vec2 pos;
layout(location = 0) out vec2 v_uv;

V2F fullscreen(Quad a) {
    return V2F(vec4(a.pos, 0.0, 1.0), a.pos * 0.5 + 0.5);
}

void main() {
    V2F result = fullscreen(Quad(pos));
    gl_Position = result.position;
    v_uv = result.uv;
    gl_Position = vec4(gl_Position.x, -gl_Position.y, (gl_Position.z + gl_Position.w) * 0.5, gl_Position.w);
}
