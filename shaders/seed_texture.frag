#version 430
// lbl: the seed's GPU mapping, one fragment per texel of an RGBA32F texture.
// Site (i, j, k) and direction m live at texel ((k % K) * N + i, j * Q + m),
// channel k / K, with K = N / 4: four sites per texel, a site's directions
// side by side. Gather form: photon_m(r) = [C photon(r - c_m)]_m, where C is
// the collision at the source site (the stored values have streamed, not yet
// collided). {{NAME}} placeholders are filled by the generator; the pull and
// the site numbering are generated from the C++ templates the CPU side runs.
layout(location = 0) out vec4 result;
layout(binding = 0) uniform sampler2D current;
layout(std430, binding = 2) readonly buffer Inflow { float inflow[]; };
layout(std430, binding = 3) readonly buffer Density { float density[]; };

const int Q = {{Q}};
const int N = {{N}};
const int K = N / 4;
const ivec3 C[Q] = ivec3[Q]({{VELOCITIES}});

{{INDEX_FUNCTIONS}}
{{COLLIDE}}
float photon(ivec3 r, int n) {
    return texelFetch(current, ivec2((r.z % K) * N + r.x, r.y * Q + n), 0)[r.z / K];
}

void main() {
    ivec2 texel = ivec2(gl_FragCoord.xy);
    int i = texel.x % N, kq = texel.x / N, j = texel.y / Q, m = texel.y % Q;
    for (int c = 0; c < 4; ++c) {
        ivec3 r = ivec3(i, j, kq + c * K);
        ivec3 s;
        if (pull_source(r, C[m], s)) {
            result[c] = inflow[m];
            continue;
        }
        float f[Q];
        for (int n = 0; n < Q; ++n) f[n] = photon(s, n);
        collide(f, {{DENSITY_AT_SOURCE}});
        result[c] = f[m];
    }
}
