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

float noise_hash12(vec2 p) {
    vec3 p3 = fract(p.xyx * 0.1031);
    p3 += dot(p3, p3.yzx + 33.33);
    return fract((p3.x + p3.y) * p3.z);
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
