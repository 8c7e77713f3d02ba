// Declarations shared by the slicing shaders: the parameters and the specialisation constants
// that pick mode, flags and geometry, so each pipeline holds only its own branch.
layout(constant_id = kSpecMode) const int kMode = 0;
layout(constant_id = kSpecFlags) const int kFlags = 0;
layout(constant_id = kSpecGeometry) const int kGeometry = 0;

layout(std140, binding = kSliceBindingParams) uniform Params { FrameParams frame; SliceParams slice; };

mat4 view_proj() { return mat4(slice.view_proj[0], slice.view_proj[1], slice.view_proj[2], slice.view_proj[3]); }
