#version 330 core

struct F {
    vec4 position;
    vec3 n;
    float d;
};

in vec3 v_n;
in float v_d;
layout(location = 0) out vec4 out_color;

vec4 fs(F v) {
    return vec4(normalize(v.n) * 0.5 + 0.5, v.d);
}

void main() {
    out_color = fs(F(gl_FragCoord, v_n, v_d));
}
