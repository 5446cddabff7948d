#version 300 es
precision highp float;
precision highp int;
precision highp sampler2D;

layout(std140) uniform P {
    int n;
} p;

layout(location = 0) out vec4 out_color;

float total(int n) {
    float acc = 0.0;
    int i_end = n * 2;
    for (int i = 0; i < i_end; i += 1) {
        if (i == 3) {
            continue;
        }
        if (i > 10) {
            break;
        }
        acc += float(i);
    }
    for (int j = 10; j > 0; j -= 2) {
        acc -= float(j);
    }
    int k_end = n;
    for (int k = 0; k < k_end; k += 1) {
        n -= 1;
    }
    return acc;
}

vec4 loops() {
    return vec4(total(p.n));
}

void main() {
    out_color = loops();
}
