#version 430 core
// Rows of a stencil table applied to this frame's control values, as OpenSubdiv's
// GLComputeEvaluator applies its stencils (render/patch_compute.py runs it; the CPU's twin is a
// sparse product, PatchTable.control_points): each output point a weighted sum of control values,
// the rows' taps in CSR form. Used for the patch points and for every piece's samples.
//
// Each row is summed relative to an origin, a control vertex its group of rows shares (a patch's
// points, a piece's samples), and written so too: the differences the tessellation levels measure
// (chords, second differences of a net) come out of float32 without the cancellation of
// subtracting large, nearly equal positions. The output holds the points, then (from u_rows on)
// the points less their origins.
layout(local_size_x = 64) in;

struct Tap {
    int column;
    float weight;
};

layout(std430, binding = 0) writeonly buffer StencilOutput { vec4 stencil_output[]; };
layout(std430, binding = 1) readonly buffer ControlValues { vec4 control_values[]; };
layout(std430, binding = 2) readonly buffer StencilRows { int stencil_rows[]; };  // each row's first tap, then the end
layout(std430, binding = 3) readonly buffer StencilTaps { Tap stencil_taps[]; };
layout(std430, binding = 4) readonly buffer StencilOrigins { int stencil_origins[]; };  // each row's origin

uniform int u_rows;

void main() {
    int row = int(gl_GlobalInvocationID.x);
    if (row >= u_rows) {
        return;
    }
    vec4 origin = control_values[stencil_origins[row]];
    vec4 sum = vec4(0.0);
    float weights = 0.0;
    for (int k = stencil_rows[row]; k < stencil_rows[row + 1]; ++k) {
        sum += stencil_taps[k].weight * (control_values[stencil_taps[k].column] - origin);
        weights += stencil_taps[k].weight;
    }
    stencil_output[row] = sum + weights * origin;
    stencil_output[u_rows + row] = sum;
}
