#include "b.wgsl"
fn a() {}
