#version 430 core
// The tessellation evaluation stage of patch tables drawn without a surface's
// parameters (the side capture, shadow maps of undisplaced surfaces).
#include "subdivision/evaluation.glsl"
