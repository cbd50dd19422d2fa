#version 430
// lbl: one fused stream-collide step in gather (pull) form, one invocation per
// site. Generated from this scaffolding: {{NAME}} placeholders are filled with
// the scene's constants and the collision's site update. Only the buffers the
// scene needs are declared: the inflow where a face is open, the density for a
// density field.
layout(local_size_x = {{GROUP_SIZE}}) in;

layout(std430, binding = 0) readonly buffer Current { float current[]; };
layout(std430, binding = 1) writeonly buffer Next { float next[]; };
{{INFLOW_BUFFER}}
{{DENSITY_BUFFER}}
const int Q = {{Q}};
const int FIRST = {{FIRST_DIRECTION}};  // 1: the rest direction is left out (it stays 0)
const ivec3 EXTENTS = ivec3({{NX}}, {{NY}}, {{NZ}});
const bvec3 PERIODIC = bvec3({{PERIODIC_X}}, {{PERIODIC_Y}}, {{PERIODIC_Z}});
const ivec3 C[Q] = ivec3[Q]({{VELOCITIES}});

uint population(uint site, int i) { return {{LAYOUT_INDEX}}; }

{{COLLIDE}}
void main() {
    uint site = gl_GlobalInvocationID.x;
    if (site >= uint(EXTENTS.x * EXTENTS.y * EXTENTS.z)) return;
    ivec3 r = ivec3(int(site) % EXTENTS.x, (int(site) / EXTENTS.x) % EXTENTS.y, int(site) / (EXTENTS.x * EXTENTS.y));
    float f[Q];
    for (int i = 0; i < FIRST; ++i) f[i] = 0.0;
    for (int i = FIRST; i < Q; ++i) {
        ivec3 s = r - C[i];
        bvec3 outside = bvec3(s.x < 0 || s.x >= EXTENTS.x, s.y < 0 || s.y >= EXTENTS.y, s.z < 0 || s.z >= EXTENTS.z);
        s = (s + EXTENTS) % EXTENTS;
        bool from_outside = any(bvec3(outside.x && !PERIODIC.x, outside.y && !PERIODIC.y, outside.z && !PERIODIC.z));
        uint source = uint(s.x + EXTENTS.x * (s.y + EXTENTS.y * s.z));
        f[i] = {{PULL}};
    }
{{COLLIDE_CALL}}
    for (int i = FIRST; i < Q; ++i) next[population(site, i)] = f[i];
}
