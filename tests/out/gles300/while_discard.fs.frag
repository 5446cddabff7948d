#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;

struct V2F {
    vec4 position;
    vec2 uv;
    int cell;
};

layout(std140) uniform P {
    int n;
    float gain;
    bool invert;
} p;

in vec2 v_uv;
flat in int v_cell;
layout(location = 0) out vec4 out_color;

int sk_floor_div(int a, int b) {
    int q = a / b;  // GLSL truncates toward zero; Python floors
    int r = a - q * b;
    return (r != 0 && (r < 0) != (b < 0)) ? q - 1 : q;
}

int sk_floor_mod(int a, int b) {
    int r = a - a / b * b;  // GLSL's % is undefined for negative operands
    return (r != 0 && (r < 0) != (b < 0)) ? r + b : r;
}

vec4 fs(V2F v) {
    vec4 c = vec4(0.0, 0.0, 0.0, 1.0);
    int i = 0;
    while (i < p.n) {
        i += 1;
        if (sk_floor_mod(i, 2) == 0) {
            continue;
        }
        c.xy += vec2(v.uv.x * p.gain, float(sk_floor_div(v.cell, 3)));
    }
    if (p.invert) {
        c.xyz = 1.0 - c.xyz;
    }
    if (c.x < 0.0) {
        discard;
    }
    return c;
}

void main() {
    out_color = fs(V2F(gl_FragCoord, v_uv, v_cell));
}
