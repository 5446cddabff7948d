#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;

struct Out {
    vec4 position;
    uint id;
    uint hashed;
};

layout(std140) uniform Bits {
    uint seed;
    uint mask;
    int shift;
} bits;

flat in uint v_id;
flat in uint v_hashed;
layout(location = 0) out vec4 out_color;

vec4 fs(Out v) {
    uint low = v.hashed & bits.mask;
    uint high = (v.hashed >> uint(bits.shift)) % 7u;
    uint k = v.id / 3u + uint(int(low) - 1);
    return vec4(float(low) / 255.0, float(high) / 7.0, float(k % 2u), 1.0);
}

void main() {
    out_color = fs(Out(gl_FragCoord, v_id, v_hashed));
}
