#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;

struct Quad {
    vec2 pos;
};

struct V2F {
    vec4 position;
    vec2 uv;
};

layout(location = 0) in vec2 pos;
out vec2 v_uv;

V2F fullscreen(Quad a) {
    return V2F(vec4(a.pos, 0.0, 1.0), a.pos * 0.5 + 0.5);
}

void main() {
    V2F result = fullscreen(Quad(pos));
    gl_Position = result.position;
    v_uv = result.uv;
}
