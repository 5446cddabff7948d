#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;

struct Light {
    vec3 dir;
    vec3 color;
};

struct V2F {
    vec4 position;
    vec2 uv;
    int id;
    vec3 normal;
};

layout(std140) uniform Params {
    float time;
    mat2 rot;
    mat3 basis;
    bool enabled;
    int count;
    vec3 tint;
} params;

uniform sampler2D albedo;

in vec2 v_uv;
flat in int v_id;
in vec3 v_normal;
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

int cells(int i, int n) {
    return sk_floor_div(i, n) + sk_floor_mod(i, n);
}

vec3 lambert(Light l, vec3 n) {
    return l.color * max(dot(n, l.dir), 0.0);
}

vec4 shade(V2F v) {
    if (v.uv.x < 0.0) {
        discard;
    }
    vec4 input_ = texture(albedo, v.uv);
    vec3 acc = vec3(0.0, 0.0, 0.0);
    int j = 0;
    while (j < 2) {
        j += 1;
        if (j == 1) {
            continue;
        }
        acc += input_.xyz * float(cells(j - 3, 2));
    }
    int k = 0;
    while (k < params.count) {
        k += 1;
        if (k > 10) {
            break;
        }
    }
    vec3 c = acc + lambert(Light(vec3(0.70710677, 0.70710677, 0.0), params.tint), v.normal);
    c.xz = c.zx;
    if (!params.enabled) {
        return vec4(c, 1.0);
    }
    float f = floor(fract(params.time) / 0.25) + mod(v.position.x, 2.0);
    return sk_floor_mod(v.id, 2) == 0 ? vec4(c * f, 1.0) : vec4(clamp(c, 0.0, 1.0), roundEven(f));
}

void main() {
    out_color = shade(V2F(gl_FragCoord, v_uv, v_id, v_normal));
}
