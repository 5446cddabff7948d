#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;

struct palette_Swatch {
    vec3 base;
    float weight;
};

struct Px {
    vec4 position;
    vec2 uv;
};

in vec2 v_uv;
layout(location = 0) out vec4 out_color;

uvec2 noise_cell2(vec2 p) {
    return uvec2(ivec2(floor(p)));
}

uvec2 noise_pcg2d(uvec2 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * 1664525u;
    v.y += v.x * 1664525u;
    v ^= v >> uvec2(16u, 16u);
    v.x += v.y * 1664525u;
    v.y += v.x * 1664525u;
    v ^= v >> uvec2(16u, 16u);
    return v;
}

float noise_unit24(uint h) {
    return float(h >> 8u) * 5.9604645e-08;
}

float noise_hash12(vec2 p) {
    return noise_unit24(noise_pcg2d(noise_cell2(p)).x);
}

vec3 palette_tone(palette_Swatch s, float x) {
    return pow(s.base * x, vec3(0.45454544, 0.45454544, 0.45454544)) * s.weight;
}

vec4 shade(Px v) {
    palette_Swatch s = palette_Swatch(vec3(v.uv, 0.5), 0.75);
    return vec4(palette_tone(s, noise_hash12(v.uv * 64.0)), 0.45454544);
}

void main() {
    out_color = shade(Px(gl_FragCoord, v_uv));
}
