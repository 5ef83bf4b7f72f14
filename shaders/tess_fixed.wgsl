// The tessellator's 16.16 fixed point, in which pattern points are made and, in adaptive
// mode, handed to the vertex stage (src/tess/general.rs computes in the same).
const FRACTION_BITS: u32 = 16u;
const FXP_ONE: u32 = 65536u;
