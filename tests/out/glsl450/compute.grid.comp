#version 450
layout(local_size_x = 8, local_size_y = 8, local_size_z = 1) in;

struct CS {
    uvec3 gid;
};

layout(std430, set = 0, binding = 0) buffer OutData {
    ivec2 data[];
} out_data;

int sk_floor_div(int a, int b) {
    int q = a / b;  // GLSL truncates toward zero; Python floors
    int r = a - q * b;
    return (r != 0 && (r < 0) != (b < 0)) ? q - 1 : q;
}

int sk_floor_mod(int a, int b) {
    int r = a - a / b * b;  // GLSL's % is undefined for negative operands
    return (r != 0 && (r < 0) != (b < 0)) ? r + b : r;
}

ivec2 grid(CS c) {
    int x = int(c.gid.x) - 4;
    return ivec2(sk_floor_div(x, 3), sk_floor_mod(x, -3));
}

void main() {
    uvec3 size = gl_NumWorkGroups * gl_WorkGroupSize;
    uvec3 gid = gl_GlobalInvocationID;
    out_data.data[gid.x + gid.y * size.x + gid.z * size.x * size.y] = grid(CS(gl_GlobalInvocationID));
}
