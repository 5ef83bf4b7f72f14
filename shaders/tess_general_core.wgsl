// OpenGL's triangle tessellator in general, shared by the GPU twin of the CPU reference
// (tess_general.wgsl) and the adaptive draw (tess_adaptive.wgsl). It mirrors
// src/tess/general.rs step for step, in the same 16.16 fixed point, so that all three agree to
// the bit. The including shader stores what it makes: it defines
// `store_point(b, index, u, v)` and `store_triangle(b, index, x, y, z)`, which receive each
// point's and triangle's index within the patch (below the builder's room).

#include "tess_fixed.wgsl"

// Rust twin: `render::tess::general_pattern::PatchLevels`.
struct PatchLevels {
    outer: array<f32, 3>,
    inner: f32,
}

const SPACING_EQUAL: u32 = 0u;
const SPACING_FRACTIONAL_ODD: u32 = 1u;
const SPACING_FRACTIONAL_EVEN: u32 = 2u;

const FXP_HALF: u32 = 32768u;
const FXP_THIRD: u32 = 21845u;
const FXP_TWO_THIRDS: u32 = 43690u;
const FXP_EPSILON: f32 = 1.52587890625e-5;

// What `Factor` holds in Rust: one level's layout on a side.
struct Factor {
    odd: bool,
    half_points: u32,
    points: u32,
    half_fraction: u32,
    split_point: u32,
    inv_floor_segments: u32,
    inv_ceil_segments: u32,
}

fn reciprocal(n: u32) -> u32 {
    if n == 0u {
        return 0xffffffffu;
    }
    return (FXP_ONE + n / 2u) / n;
}

fn ceil_fxp(x: u32) -> u32 {
    if (x & (FXP_ONE - 1u)) != 0u {
        return (x & ~(FXP_ONE - 1u)) + FXP_ONE;
    }
    return x;
}

fn floor_fxp(x: u32) -> u32 {
    return x & ~(FXP_ONE - 1u);
}

fn remove_msb(v: u32) -> u32 {
    if v == 0u {
        return 0u;
    }
    return v & ~(1u << firstLeadingBit(v));
}

fn to_fixed(f: f32) -> u32 {
    // Levels up to 64 have at most 24 significant bits, so this is exact before rounding.
    return u32(round(f * 65536.0));
}

fn make_factor(level: u32, odd: bool) -> Factor {
    var half = (level + 1u) / 2u;
    if odd || half == FXP_HALF {
        half += FXP_HALF;
    }
    let floor_h = floor_fxp(half);
    let ceil_h = ceil_fxp(half);
    var f: Factor;
    f.odd = odd;
    f.half_points = ceil_h >> FRACTION_BITS;
    if ceil_h == floor_h {
        f.split_point = f.half_points + 1u;
    } else if odd {
        if floor_h == FXP_ONE {
            f.split_point = 0u;
        } else {
            f.split_point = (remove_msb((floor_h >> FRACTION_BITS) - 1u) << 1u) + 1u;
        }
    } else {
        f.split_point = (remove_msb(floor_h >> FRACTION_BITS) << 1u) + 1u;
    }
    let odd_u = select(0u, 1u, odd);
    f.inv_floor_segments = reciprocal(((floor_h * 2u) >> FRACTION_BITS) - odd_u);
    f.inv_ceil_segments = reciprocal(((ceil_h * 2u) >> FRACTION_BITS) - odd_u);
    if odd {
        f.points = (ceil_fxp(FXP_HALF + (level + 1u) / 2u) * 2u) >> FRACTION_BITS;
    } else {
        f.points = ((ceil_fxp((level + 1u) / 2u) * 2u) >> FRACTION_BITS) + 1u;
    }
    f.half_fraction = half - floor_h;
    return f;
}

fn place(f: Factor, point: u32) -> u32 {
    var i = point;
    let flip = i >= f.half_points;
    if flip {
        i = 2u * f.half_points - i - select(0u, 1u, f.odd);
    }
    if i == f.half_points {
        return FXP_HALF;
    }
    var on_floor = i;
    if i > f.split_point {
        on_floor = i - 1u;
    }
    let floor_at = on_floor * f.inv_floor_segments;
    let ceil_at = i * f.inv_ceil_segments;
    let at = (floor_at * (FXP_ONE - f.half_fraction) + ceil_at * f.half_fraction + FXP_HALF) >> FRACTION_BITS;
    if flip {
        return FXP_ONE - at;
    }
    return at;
}

// The patch being built: where its slices start, how full they are, and the wrap of a ring's
// last side (`Wrap` in Rust).
struct Builder {
    // Where the patch's points and triangles go, as the including shader reads them.
    point_base: u32,
    triangle_base: u32,
    // How many of each it has room for; the counts below go on past it, so an overflow shows.
    point_room: u32,
    triangle_room: u32,
    points: u32,
    triangles: u32,
    wrapping: bool,
    inside_delta: u32,
    inside_last: u32,
    inside_first: u32,
    outside_base: u32,
    outside_delta: u32,
    outside_last: u32,
    outside_first: u32,
}

fn add_point(b: ptr<function, Builder>, u: u32, v: u32) {
    if (*b).points < (*b).point_room {
        store_point(b, (*b).points, u, v);
    }
    (*b).points += 1u;
}

fn real_index(b: ptr<function, Builder>, i: u32) -> u32 {
    if !(*b).wrapping {
        return i;
    }
    if i >= (*b).outside_base {
        if i == (*b).outside_last {
            return (*b).outside_first;
        }
        return i + (*b).outside_delta;
    }
    if i == (*b).inside_last {
        return (*b).inside_first;
    }
    return i + (*b).inside_delta;
}

fn clockwise(b: ptr<function, Builder>, x: u32, y: u32, z: u32) {
    if (*b).triangles < (*b).triangle_room {
        store_triangle(b, (*b).triangles, real_index(b, x), real_index(b, y), real_index(b, z));
    }
    (*b).triangles += 1u;
}

fn generate_points(b: ptr<function, Builder>, outer_in: array<Factor, 3>, inner: Factor) {
    // Arrays indexed at run time live in memory.
    var outer = outer_in;
    for (var edge = 0u; edge < 3u; edge++) {
        let f = outer[edge];
        let end = f.points - 1u;
        for (var i = 0u; i < end; i++) {
            var q = end - i;
            if edge % 2u == 1u {
                q = i;
            }
            let at = place(f, q);
            if edge == 0u {
                add_point(b, 0u, at);
            } else if edge == 1u {
                add_point(b, at, 0u);
            } else {
                add_point(b, at, FXP_ONE - at);
            }
        }
    }
    for (var ring = 1u; ring < inner.points / 2u; ring++) {
        let end = inner.points - 1u - ring;
        let perp = (place(inner, ring) * FXP_TWO_THIRDS + FXP_HALF) >> FRACTION_BITS;
        let inset = (perp + 1u) / 2u;
        for (var edge = 0u; edge < 3u; edge++) {
            for (var i = ring; i < end; i++) {
                var q = end - (i - ring);
                if edge % 2u == 1u {
                    q = i;
                }
                let at = place(inner, q);
                if edge == 0u {
                    add_point(b, perp, at - inset);
                } else if edge == 1u {
                    add_point(b, at - inset, perp);
                } else {
                    add_point(b, at - inset, FXP_ONE - (at - inset) - perp);
                }
            }
        }
    }
    if !inner.odd {
        add_point(b, FXP_THIRD, FXP_THIRD);
    }
}

fn stitch_regular(b: ptr<function, Builder>, inside_points: u32, inside_start: u32, outside_start: u32) {
    var inside = inside_start;
    var outside = outside_start;
    clockwise(b, outside, outside + 1u, inside);
    outside += 1u;
    let half = inside_points / 2u;
    for (var p = 0u; p + 1u < inside_points; p++) {
        if p < half {
            clockwise(b, outside, inside + 1u, inside);
            clockwise(b, outside, outside + 1u, inside + 1u);
        } else {
            clockwise(b, inside, outside, outside + 1u);
            clockwise(b, inside, outside + 1u, inside + 1u);
        }
        inside += 1u;
        outside += 1u;
    }
    clockwise(b, outside, outside + 1u, inside);
}

// Where the i-th point to appear on a half side ends up (`RULER_POSITION` in Rust), and the
// walk's bounds for a half of h points.
var<private> RULER_POSITION: array<u32, 33> = array<u32, 33>(0u, 32u, 16u, 8u, 17u, 4u, 18u, 9u, 19u, 2u, 20u, 10u, 21u, 5u, 22u, 11u, 23u,
    1u, 24u, 12u, 25u, 6u, 26u, 13u, 27u, 3u, 28u, 14u, 29u, 7u, 30u, 15u, 31u);
var<private> LOOP_START: array<u32, 33> = array<u32, 33>(1u, 1u, 17u, 9u, 9u, 5u, 5u, 5u, 5u, 3u, 3u, 3u, 3u, 3u, 3u, 3u, 3u, 2u, 2u, 2u, 2u,
    2u, 2u, 2u, 2u, 2u, 2u, 2u, 2u, 2u, 2u, 2u, 2u);
var<private> LOOP_END: array<u32, 33> = array<u32, 33>(0u, 0u, 17u, 17u, 25u, 25u, 25u, 25u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 29u, 31u,
    31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 31u, 32u);

fn stitch_transition(b: ptr<function, Builder>, inside_start: u32, inside_f: Factor, outside_start: u32, outside_f: Factor) {
    var inside = inside_start;
    var outside = outside_start;
    let inside_half = inside_f.half_points - select(0u, 1u, inside_f.odd);
    let outside_half = outside_f.half_points - select(0u, 1u, outside_f.odd);
    let start = min(LOOP_START[inside_half], LOOP_START[outside_half]);
    let end = max(LOOP_END[inside_half], LOOP_END[outside_half]);
    if RULER_POSITION[0] < outside_half {
        clockwise(b, outside, outside + 1u, inside);
        outside += 1u;
    }
    for (var i = start; i <= end; i++) {
        if RULER_POSITION[i] < inside_half {
            clockwise(b, inside, outside, inside + 1u);
            inside += 1u;
        }
        if RULER_POSITION[i] < outside_half {
            clockwise(b, outside, outside + 1u, inside);
            outside += 1u;
        }
    }
    if inside_f.odd && outside_f.odd {
        clockwise(b, inside, outside, inside + 1u);
        clockwise(b, inside + 1u, outside, outside + 1u);
        inside += 1u;
        outside += 1u;
    } else if !inside_f.odd && outside_f.odd {
        clockwise(b, inside, outside, outside + 1u);
        outside += 1u;
    } else if inside_f.odd && !outside_f.odd {
        clockwise(b, inside, outside, inside + 1u);
        inside += 1u;
    }
    for (var i = end; i >= start && i <= end; i--) {
        if RULER_POSITION[i] < outside_half {
            clockwise(b, outside, outside + 1u, inside);
            outside += 1u;
        }
        if RULER_POSITION[i] < inside_half {
            clockwise(b, inside, outside, inside + 1u);
            inside += 1u;
        }
        if i == 0u {
            break;
        }
    }
    if RULER_POSITION[0] < outside_half {
        clockwise(b, outside, outside + 1u, inside);
        outside += 1u;
    }
}

fn generate_connectivity(b: ptr<function, Builder>, outer: array<Factor, 3>, inner: Factor) {
    let rings = (inner.points + 1u) / 2u;
    var outside_factor = outer;
    var outside_points = array<u32, 3>(outer[0].points, outer[1].points, outer[2].points);
    var inside_base = outer[0].points + outer[1].points + outer[2].points - 3u;
    var outside_base = 0u;
    for (var ring = 1u; ring < rings; ring++) {
        let inside_points = inner.points - 2u * ring;
        let first_inside = inside_base;
        let first_outside = outside_base;
        for (var edge = 0u; edge < 3u; edge++) {
            var inside_at = inside_base;
            var outside_at = outside_base;
            if edge == 2u {
                let patch_base = inside_points;
                (*b).wrapping = true;
                (*b).inside_delta = inside_base;
                (*b).inside_last = inside_points - 1u;
                (*b).inside_first = first_inside;
                (*b).outside_base = patch_base;
                (*b).outside_delta = outside_base - patch_base;
                (*b).outside_last = patch_base + outside_points[edge] - 1u;
                (*b).outside_first = first_outside;
                inside_at = 0u;
                outside_at = patch_base;
            }
            if ring == 1u {
                stitch_transition(b, inside_at, inner, outside_at, outside_factor[edge]);
            } else {
                stitch_regular(b, inside_points, inside_at, outside_at);
            }
            (*b).wrapping = false;
            outside_base += outside_points[edge] - 1u;
            inside_base += inside_points - 1u;
            outside_points[edge] = inside_points;
        }
        outside_factor = array<Factor, 3>(inner, inner, inner);
    }
    if inner.odd {
        clockwise(b, outside_base, outside_base + 1u, outside_base + 2u);
    }
}

fn spacing_bounds(spacing: u32) -> vec2<f32> {
    if spacing == SPACING_FRACTIONAL_ODD {
        return vec2<f32>(1.0, 63.0);
    }
    if spacing == SPACING_FRACTIONAL_EVEN {
        return vec2<f32>(2.0, 64.0);
    }
    return vec2<f32>(1.0, 64.0);
}

// The parity a level is tessellated with (`odd_of` in Rust).
fn level_is_odd(spacing: u32, level: f32, is_inner: bool) -> bool {
    if spacing == SPACING_FRACTIONAL_ODD {
        return true;
    }
    if spacing == SPACING_FRACTIONAL_EVEN {
        return false;
    }
    return u32(level) % 2u == 1u && !(is_inner && level == 1.0);
}

fn round_level(spacing: u32, level: f32) -> f32 {
    if spacing == SPACING_EQUAL {
        return ceil(level);
    }
    return level;
}

// A patch's levels after GL's clamping and rounding, as factors (`Processed` in Rust).
struct Processed {
    // An outer level <= 0 or NaN: GL draws nothing of the patch.
    discarded: bool,
    // Every level is 1: the patch is one triangle.
    minimal: bool,
    outer: array<Factor, 3>,
    inner: Factor,
}

fn process_levels(levels_in: PatchLevels, spacing: u32) -> Processed {
    var l = levels_in;
    var p: Processed;
    for (var e = 0u; e < 3u; e++) {
        // A NaN fails every comparison.
        if !(l.outer[e] > 0.0) {
            p.discarded = true;
            return p;
        }
    }
    let bounds = spacing_bounds(spacing);
    var outer_level: array<f32, 3>;
    var above_one = false;
    for (var e = 0u; e < 3u; e++) {
        outer_level[e] = round_level(spacing, clamp(l.outer[e], bounds.x, bounds.y));
        above_one = above_one || outer_level[e] > 1.0 + FXP_EPSILON / 2.0;
    }
    var inner_low = bounds.x;
    if spacing == SPACING_FRACTIONAL_ODD && above_one {
        inner_low = bounds.x + FXP_EPSILON;
    }
    var inner_level = inner_low;
    if l.inner == l.inner {
        inner_level = clamp(l.inner, inner_low, bounds.y);
    }
    inner_level = round_level(spacing, inner_level);
    var all_one = to_fixed(inner_level) == FXP_ONE;
    for (var e = 0u; e < 3u; e++) {
        let fxp = to_fixed(outer_level[e]);
        all_one = all_one && fxp == FXP_ONE;
        p.outer[e] = make_factor(fxp, level_is_odd(spacing, outer_level[e], false));
    }
    p.minimal = spacing != SPACING_FRACTIONAL_EVEN && all_one;
    p.inner = make_factor(to_fixed(inner_level), level_is_odd(spacing, inner_level, true));
    p.inner.points = max(p.inner.points, select(3u, 4u, p.inner.odd));
    return p;
}

// How many points (x) and triangles (y) `tessellate` makes of these levels, without making
// them (`counts` in src/tess/general.rs, which says why the sums are these).
fn pattern_counts(levels: PatchLevels, spacing: u32) -> vec2<u32> {
    let p = process_levels(levels, spacing);
    if p.discarded {
        return vec2<u32>(0u, 0u);
    }
    if p.minimal {
        return vec2<u32>(3u, 1u);
    }
    let boundary = p.outer[0].points + p.outer[1].points + p.outer[2].points - 3u;
    var points = boundary + select(1u, 0u, p.inner.odd);
    for (var ring = 1u; ring < p.inner.points / 2u; ring++) {
        points += 3u * (p.inner.points - 1u - 2u * ring);
    }
    return vec2<u32>(points, 2u * points - boundary - 2u);
}

fn tessellate(b: ptr<function, Builder>, levels: PatchLevels, spacing: u32) {
    let p = process_levels(levels, spacing);
    if p.discarded {
        return;
    }
    if p.minimal {
        add_point(b, 0u, FXP_ONE);
        add_point(b, 0u, 0u);
        add_point(b, FXP_ONE, 0u);
        clockwise(b, 0u, 1u, 2u);
        return;
    }
    generate_points(b, p.outer, p.inner);
    generate_connectivity(b, p.outer, p.inner);
}
