#include "a.wgsl"
