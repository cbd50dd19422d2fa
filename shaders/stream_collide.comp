#version 430
// lbl: one fused stream-collide step in gather (pull) form, one invocation per
// site. Generated from this scaffolding: {{NAME}} placeholders are filled with
// the scene's constants, the index arithmetic (the layout's population index,
// the site numbering and the pull, generated from the C++ templates the CPU
// side runs) and the collision's site update. Only the buffers the scene needs
// are declared: the inflow where a face is open, the density for a density
// field, a source's strength where the lighting adds one.
layout(local_size_x = {{GROUP_SIZE}}) in;

layout(std430, binding = 0) readonly buffer Current { float current[]; };
layout(std430, binding = 1) writeonly buffer Next { float next[]; };
{{INFLOW_BUFFER}}
{{DENSITY_BUFFER}}
{{SOURCE_BUFFER}}
const int Q = {{Q}};
const int FIRST = {{FIRST_DIRECTION}};  // 1: the rest direction is left out (it stays 0)
const uint SITES = {{SITES}}u;
const ivec3 C[Q] = ivec3[Q]({{VELOCITIES}});

{{INDEX_FUNCTIONS}}
{{COLLIDE}}
void main() {
    uint site = gl_GlobalInvocationID.x;
    if (site >= SITES) return;
    ivec3 r;
    site_coordinates(site, r);
    float f[Q];
    for (int i = 0; i < FIRST; ++i) f[i] = 0.0;
    for (int i = FIRST; i < Q; ++i) {
        ivec3 s;
        bool from_outside = pull_source(r, C[i], s);
        f[i] = {{PULL}};
    }
{{COLLIDE_CALL}}
{{SOURCE_CALL}}
    for (int i = FIRST; i < Q; ++i) next[population(site, i)] = f[i];
}
