#version 450
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

struct CS {
    uvec3 gid;
    uint lidx;
};

layout(std140, set = 0, binding = 0) uniform K {
    float scale;
    int sample_;
} k;

layout(set = 0, binding = 1) uniform sampler2D src;

layout(std430, set = 0, binding = 2) buffer OutData {
    vec4 data[];
} out_data;

int sk_floor_div(int a, int b) {
    int q = a / b;  // GLSL truncates toward zero; Python floors
    int r = a - q * b;
    return (r != 0 && (r < 0) != (b < 0)) ? q - 1 : q;
}

vec2 texture_(vec2 filter_, int common_) {
    vec2 output_ = filter_ * float(sk_floor_div(common_, 2));
    return output_;
}

vec4 fill(CS c) {
    vec2 smooth_ = texture_(vec2(c.gid.xy) * k.scale, k.sample_);
    vec4 t = texelFetch(src, ivec2(c.gid.xy), 0);
    return vec4(smooth_, float(c.lidx), t.w) + t * -2.1474836e+09;
}

void main() {
    uvec3 size = gl_NumWorkGroups * gl_WorkGroupSize;
    uvec3 gid = gl_GlobalInvocationID;
    out_data.data[gid.x + gid.y * size.x + gid.z * size.x * size.y] = fill(CS(gl_GlobalInvocationID, gl_LocalInvocationIndex));
}
