// The tessellation pre-pass: builds the pattern of one patch at the current level, its points
// and its triangles as indices (OpenGL's equal_spacing tessellator; src/tess/pattern.rs has the
// rules and the CPU reference this must equal). The displaced draw then runs it once per patch.
#include "tess_common.wgsl"

// Rust twin: `render::tess::displacement::TessParams`.
struct TessParams {
    level: u32,
    // Points and triangles in one patch at `level`.
    points: u32,
    triangles: u32,
    // 3 for triangles, 6 for the line-list wireframe (each triangle's three edges).
    indices_per_triangle: u32,
    // Patches the index list covers.
    copies: u32,
}

@group(0) @binding(0) var<uniform> params: TessParams;
@group(0) @binding(1) var<storage, read_write> points: array<PatternPoint>;
@group(0) @binding(2) var<storage, read_write> indices: array<u32>;

// Corner c of ring r: weight 1 - 4r/(3n) at corner c, 2r/(3n) at the other two.
fn ring_corner(n: u32, r: u32, c: u32) -> vec3<f32> {
    let off = 2.0 * f32(r) / (3.0 * f32(n));
    var b = vec3<f32>(off);
    b[c] = 1.0 - 2.0 * off;
    return b;
}

// Index of ring r's first point: rings before it hold 3(n - 2k) points each.
fn ring_start(n: u32, r: u32) -> u32 {
    return 3u * (r * n - r * (r - 1u));
}

// Index of point j (0..=m, wrapping onto the next side at m) of side `side` of ring r, or of
// the centre when the ring has no segments (even n).
fn point_index(n: u32, r: u32, side: u32, j: u32) -> u32 {
    let m = n - 2u * r;
    if m == 0u {
        return params.points - 1u;
    }
    return ring_start(n, r) + (side * m + j) % (3u * m);
}

fn make_point(n: u32, p: u32) -> PatternPoint {
    var pt: PatternPoint;
    pt.level = n;
    if n == 1u {
        pt.kind = POINT_CORNER;
        pt.index = p;
        var e = vec3<f32>(0.0);
        e[p] = 1.0;
        pt.bary = e;
        return pt;
    }
    if n % 2u == 0u && p == params.points - 1u {
        pt.kind = POINT_INTERIOR;
        pt.bary = vec3<f32>(1.0 / 3.0);
        return pt;
    }
    var r = 0u;
    loop {
        if p < ring_start(n, r + 1u) || n - 2u * r <= 1u {
            break;
        }
        r += 1u;
    }
    let m = n - 2u * r;
    let local = p - ring_start(n, r);
    let side = local / m;
    let j = local % m;
    let a = ring_corner(n, r, side);
    let b = ring_corner(n, r, (side + 1u) % 3u);
    pt.bary = a + (b - a) * (f32(j) / f32(m));
    if r == 0u && j == 0u {
        pt.kind = POINT_CORNER;
        pt.index = side;
        var e = vec3<f32>(0.0);
        e[side] = 1.0;
        pt.bary = e;
    } else if r == 0u {
        pt.kind = POINT_EDGE;
        pt.index = side;
        pt.step = j;
    } else {
        pt.kind = POINT_INTERIOR;
    }
    return pt;
}

// A strip point: on the outer side (ring r) or the inner side (ring r + 1, or the centre).
fn strip_point(n: u32, r: u32, side: u32, outer: bool, j: u32) -> u32 {
    return point_index(n, select(r + 1u, r, outer), side, j);
}

// Triangle t of the pattern, in the order and with the corners of `TessPattern::new`.
fn make_triangle(n: u32, t: u32) -> vec3<u32> {
    if n == 1u {
        return vec3<u32>(0u, 1u, 2u);
    }
    // Ring r holds 3(2m - 2) triangles, or 1 when m = 1.
    var r = 0u;
    var first = 0u;
    loop {
        let m = n - 2u * r;
        let count = select(6u * m - 6u, 1u, m == 1u);
        if t < first + count {
            break;
        }
        first += count;
        r += 1u;
    }
    let m = n - 2u * r;
    if m == 1u {
        let s = ring_start(n, r);
        return vec3<u32>(s, s + 1u, s + 2u);
    }
    let local = t - first;
    let side = local / (2u * m - 2u);
    let q = local % (2u * m - 2u);
    // The same cases as `strip_triangle` in src/tess/pattern.rs.
    if q == 0u {
        return vec3<u32>(strip_point(n, r, side, true, 0u), strip_point(n, r, side, true, 1u), strip_point(n, r, side, false, 0u));
    }
    if q == 2u * m - 3u {
        return vec3<u32>(strip_point(n, r, side, true, m - 1u), strip_point(n, r, side, true, m), strip_point(n, r, side, false, m - 2u));
    }
    let j = 1u + (q - 1u) / 2u;
    let second = (q - 1u) % 2u == 1u;
    if j > m - 1u - j {
        if second {
            return vec3<u32>(strip_point(n, r, side, true, j + 1u), strip_point(n, r, side, false, j), strip_point(n, r, side, false, j - 1u));
        }
        return vec3<u32>(strip_point(n, r, side, true, j), strip_point(n, r, side, true, j + 1u), strip_point(n, r, side, false, j - 1u));
    }
    if second {
        return vec3<u32>(strip_point(n, r, side, true, j), strip_point(n, r, side, false, j), strip_point(n, r, side, false, j - 1u));
    }
    return vec3<u32>(strip_point(n, r, side, true, j), strip_point(n, r, side, true, j + 1u), strip_point(n, r, side, false, j));
}

@compute @workgroup_size(64)
fn build_pattern(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    let copy = id.y;
    let n = params.level;
    if i < params.points && copy == 0u {
        points[i] = make_point(n, i);
    }
    if i < params.triangles && copy < params.copies {
        let t = make_triangle(n, i) + vec3<u32>(copy * params.points);
        let per = params.indices_per_triangle;
        let base = (copy * params.triangles + i) * per;
        if per == 6u {
            indices[base] = t.x;
            indices[base + 1u] = t.y;
            indices[base + 2u] = t.y;
            indices[base + 3u] = t.z;
            indices[base + 4u] = t.z;
            indices[base + 5u] = t.x;
        } else {
            indices[base] = t.x;
            indices[base + 1u] = t.y;
            indices[base + 2u] = t.z;
        }
    }
}
