#include "../frame.wgsl"
