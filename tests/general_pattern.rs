//! OpenGL's general triangle tessellator on the GPU (shaders/tess_general.wgsl) against the CPU
//! reference (`tess::general`, itself held to Mesa's GL by tests/gl_tessellator.rs): the same
//! set of patches as that test, every spacing, and the same points and triangles to the bit.

mod common;

use common::tess_cases::cases;
use tessera::tess::general::{Spacing, TessLevels, tessellate};

#[test]
fn the_gpu_tessellator_builds_the_cpu_reference_for_every_case_and_spacing() {
    let h = common::Harness::new();
    let pass = h.renderer.general_pattern_pass(&h.gpu).unwrap();
    let mut checked = 0;
    for spacing in Spacing::ALL {
        let cases = cases(spacing);
        for batch in cases.chunks(256) {
            let gpu = pass.tessellate(&h.gpu, spacing, batch).unwrap();
            for (levels, gpu) in batch.iter().zip(gpu) {
                let cpu = tessellate(*levels, spacing);
                assert_eq!(gpu.points.len(), cpu.points.len(), "{levels:?} {spacing:?}: points");
                assert_eq!(gpu.triangles, cpu.triangles, "{levels:?} {spacing:?}: triangles");
                let bits = |p: &[[f32; 3]]| p.iter().map(|q| q.map(f32::to_bits)).collect::<Vec<_>>();
                assert_eq!(bits(&gpu.points), bits(&cpu.points), "{levels:?} {spacing:?}: points");
                checked += 1;
            }
        }
    }
    println!("{checked} patches: the GPU's patterns are the CPU's to the bit");
    // The check can fail: another spacing's pattern differs.
    let levels = TessLevels { outer: [3.3, 5.6, 2.2], inner: 4.4 };
    let gpu = pass.tessellate(&h.gpu, Spacing::FractionalOdd, &[levels]).unwrap().remove(0);
    assert_ne!(gpu, tessellate(levels, Spacing::FractionalEven));
    h.assert_no_errors();
}
