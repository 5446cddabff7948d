#version 450

struct In {
    vec2 pos;
    uint id;
};

struct Out {
    vec4 position;
    uint id;
    uint hashed;
};

layout(std140, set = 0, binding = 0) uniform Bits {
    uint seed;
    uint mask;
    int shift;
} bits;

layout(location = 0) in vec2 pos;
layout(location = 1) in uint id;
layout(location = 0) flat out uint v_id;
layout(location = 1) flat out uint v_hashed;

uint mix_bits(uint x, uint seed) {
    x ^= x >> 16u;
    x *= seed;
    x = x << 5u | x >> 27u;
    return x ^ ~seed;
}

Out vs(In a) {
    uint h = mix_bits(a.id, bits.seed);
    return Out(vec4(a.pos, 0.0, 1.0), a.id, h);
}

void main() {
    Out result = vs(In(pos, id));
    gl_Position = result.position;
    v_id = result.id;
    v_hashed = result.hashed;
    gl_Position = vec4(gl_Position.x, -gl_Position.y, (gl_Position.z + gl_Position.w) * 0.5, gl_Position.w);
}
