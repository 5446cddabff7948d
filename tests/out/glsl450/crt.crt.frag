#version 450

struct V2F {
    vec4 position;
    vec2 uv;
};

layout(std140, set = 0, binding = 0) uniform Params {
    vec2 resolution;
    float scan_strength;
    float chroma;
    float time;
} params;

layout(set = 0, binding = 1) uniform sampler2D screen;

layout(location = 0) in vec2 v_uv;
layout(location = 0) out vec4 out_color;

vec2 warp(vec2 uv, vec2 k) {
    vec2 p = uv * 2.0 - 1.0;
    p *= vec2(1.0 + p.y * p.y * k.x, 1.0 + p.x * p.x * k.y);
    return p * 0.5 + 0.5;
}

vec4 crt(V2F v) {
    vec2 uv = warp(v.uv, vec2(0.031, 0.041));
    if (uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0) {
        return vec4(0.0, 0.0, 0.0, 1.0);
    }
    float r = textureLod(screen, uv + vec2(params.chroma, 0.0), 0.0).x;
    float g = textureLod(screen, uv, 0.0).y;
    float b = textureLod(screen, uv - vec2(params.chroma, 0.0), 0.0).z;
    float scan = 1.0 - params.scan_strength * (0.5 - 0.5 * cos(uv.y * 240.0 * 6.2831855));
    return vec4(vec3(r, g, b) * scan, 1.0);
}

void main() {
    out_color = crt(V2F(gl_FragCoord, v_uv));
}
