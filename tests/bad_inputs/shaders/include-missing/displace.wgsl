#include "nowhere.wgsl"
