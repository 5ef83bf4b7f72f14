use super::*;

fn config(frames: u64, seed: u64) -> SoakConfig {
    SoakConfig { frames, seed, ..Default::default() }
}

#[test]
fn splitmix_matches_its_reference_values() {
    // The first outputs of SplitMix64 seeded with 1234567 (from the reference C code).
    let mut r = Rng::new(1234567);
    assert_eq!(r.next_u64(), 6457827717110365317);
    assert_eq!(r.next_u64(), 3203168211198807973);
    for _ in 0..1000 {
        let v = r.range(3, 8);
        assert!((3..=8).contains(&v));
        let u = r.unit();
        assert!((0.0..1.0).contains(&u));
    }
}

#[test]
fn one_seed_one_path_and_another_seed_another() {
    let a = plan(&config(300, 1));
    assert_eq!(a, plan(&config(300, 1)));
    assert_eq!(path_checksum(&a), path_checksum(&plan(&config(300, 1))));
    let b = plan(&config(300, 2));
    assert_ne!(path_checksum(&a), path_checksum(&b));
    // A shorter run is the start of the longer one, up to its memory readings.
    let short = plan(&config(40, 1));
    assert_eq!(
        short[..20].iter().map(|s| s.camera).collect::<Vec<_>>(),
        a[..20].iter().map(|s| s.camera).collect::<Vec<_>>()
    );
}

#[test]
fn the_path_does_everything_it_promises() {
    for seed in 0..20 {
        let c = config(300, seed);
        let steps = plan(&c);
        assert_eq!(steps.len(), 300);
        assert!(steps[0].reload && steps[0].resize);
        for s in &steps {
            assert!(s.camera.position.length() >= MIN_RADIUS - 1e-4, "seed {seed}: inside the model");
            assert!(s.camera.forward.dot(-s.camera.position.normalize()) > 0.9, "seed {seed}: looking away");
            assert!((c.min_size..=c.max_size).contains(&s.size.0) && (c.min_size..=c.max_size).contains(&s.size.1));
            let patches = s.model.triangle_count() as u64;
            let budget = if s.wireframe { c.max_triangles / 8 } else { c.max_triangles };
            assert!(patches * u64::from(triangle_count(s.tess_level)) <= budget || s.tess_level == 1);
        }
        let count = |f: &dyn Fn(&Step) -> bool| steps.iter().filter(|s| f(s)).count();
        assert!(count(&|s| s.reload) >= 8, "seed {seed}");
        assert!(count(&|s| s.resize) >= 40, "seed {seed}");
        let displaced_on_the_way = steps
            .iter()
            .enumerate()
            .filter(|(i, s)| s.detail == SurfaceDetail::Displacement && !fixed(300, *i as u64 + 1))
            .count();
        assert!(displaced_on_the_way >= 3, "seed {seed}: displacement only in the tour");
        let levels: std::collections::HashSet<u32> = steps.iter().map(|s| s.tess_level).collect();
        assert!(levels.len() >= 5, "seed {seed}: levels {levels:?}");
        let models: std::collections::HashSet<&str> = steps.iter().map(|s| s.model.name()).collect();
        let materials: std::collections::HashSet<&str> = steps.iter().map(|s| s.material).collect();
        assert_eq!((models.len(), materials.len()), (3, 3), "seed {seed}");
        let edits: Vec<(usize, &ShaderEdit)> =
            steps.iter().enumerate().filter_map(|(i, s)| s.shader.as_ref().map(|e| (i, e))).collect();
        assert!(
            matches!(edits[..], [(b, ShaderEdit::Break { .. }), (r, ShaderEdit::Restore { .. })] if r == b + FRAMES_ON_OLD_SHADERS as usize)
        );
        // The warm-up tour: every model in every material, displaced at its top level,
        // then every other technique in every material, at the largest size, filled and in
        // wireframe.
        let t = tour(300).unwrap();
        let tour_steps = &steps[(t.start - 1) as usize..(t.end - 1) as usize];
        let combos = |displaced: bool| -> std::collections::HashSet<(&str, &str, &str, bool)> {
            let steps = tour_steps.iter().filter(|s| (s.detail == SurfaceDetail::Displacement) == displaced);
            steps
                .map(|s| {
                    (s.model.name(), s.material, crate::render::pipelines::techniques::info(s.detail).name, s.wireframe)
                })
                .collect()
        };
        assert_eq!(combos(true).len(), 18, "seed {seed}");
        assert_eq!(combos(false).len(), 42, "seed {seed}");
        for s in tour_steps {
            assert_eq!(s.size, (c.max_size, c.max_size));
            if s.detail == SurfaceDetail::Displacement {
                assert_eq!(s.tess_level, c.capped_level(s.model, 64, s.wireframe));
            }
        }
        // Before each memory reading: the starting scene, size and technique, and nothing
        // but the camera changing.
        for m in memory_frames(300) {
            let quiet = &steps[(m - QUIET_FRAMES) as usize..m as usize];
            assert!(quiet[0].reload && quiet[0].resize, "seed {seed}");
            for s in quiet {
                assert_eq!(
                    (s.model, s.material, s.size, s.detail),
                    (BASE_MODEL, BASE_MATERIAL, c.base_size(), BASE_TECHNIQUE)
                );
                assert!(s.shader.is_none());
            }
            assert!(quiet[1..].iter().all(|s| !s.reload && !s.resize && s.changes.is_empty()), "seed {seed}");
        }
    }
}

#[test]
fn short_runs_fit_the_shader_edit_or_skip_it() {
    assert_eq!(shader_edit_frame(10), None);
    for frames in [24, 40, 101, 150, 200, 300, 10_000] {
        let b = shader_edit_frame(frames).unwrap_or_else(|| panic!("{frames}"));
        assert!(b + FRAMES_ON_OLD_SHADERS <= frames);
    }
    assert_eq!(memory_frames(40), vec![40]);
    assert_eq!(memory_frames(101), vec![100, 101]);
    assert_eq!(memory_frames(300), vec![100, 150, 200, 250, 300]);
    assert_eq!(memory_frames(320), vec![100, 150, 200, 250, 300, 320]);
}

#[test]
fn the_growth_judged_is_floor_to_floor_so_a_cache_that_empties_is_not_a_leak() {
    let heap = |readings: &[(u64, u64)]| -> Vec<MemorySample> {
        readings
            .iter()
            .map(|&(frame, mib)| MemorySample { frame, heap_bytes: Some(mib << 20), ..Default::default() })
            .collect()
    };
    // Seed 3's readings over 600 frames: a cache of some 37 MiB full at some readings.
    let cache = [355, 358, 358, 395, 360, 394, 394, 396, 370, 384, 384];
    let frames: Vec<u64> = memory_frames(600);
    let readings: Vec<(u64, u64)> = frames.iter().copied().zip(cache).collect();
    let g = MemoryGrowth::new(&heap(&readings), 600);
    assert_eq!(g.floors, Some((355 << 20, 370 << 20)));
    assert!(g.checked && g.judged_percent().unwrap() < GROWTH_LIMIT_PERCENT, "{g:?}");
    // Frame 100 against the end alone reads +8.2 % on the same run.
    assert!(g.end_to_end.heap.unwrap() > GROWTH_LIMIT_PERCENT);
    // A leak of 0.1 MiB a frame lifts every reading after it, the lowest too.
    let leak: Vec<(u64, u64)> = readings.iter().map(|&(f, m)| (f, m + (f - 100) / 10)).collect();
    let g = MemoryGrowth::new(&heap(&leak), 600);
    assert!(g.judged_percent().unwrap() > GROWTH_LIMIT_PERCENT, "{g:?}");
    // Where the Rust heap is counted, what tessera holds is judged instead: here flat,
    // while the C heap beside it swings with the driver's caches.
    let held: Vec<MemorySample> = heap(&readings)
        .into_iter()
        .map(|s| MemorySample { rust_heap_bytes: Some(17 << 20), gpu_allocated_bytes: Some(12 << 20), ..s })
        .collect();
    let g = MemoryGrowth::new(&held, 600);
    assert_eq!((g.judged.as_str(), g.floors), ("held", Some((29 << 20, 29 << 20))));
    assert!(g.floor_to_floor.heap.unwrap() > 4.0);
    // A run that ends before frame 100 has nothing to judge.
    let g = MemoryGrowth::new(&heap(&[(40, 350)]), 40);
    assert_eq!((g.floors, g.checked), (None, false));
}

#[test]
fn the_sphere_is_capped_and_the_cube_is_not() {
    let c = SoakConfig::default();
    assert_eq!(c.capped_level(BuiltinModel::Cube, 64, false), 64);
    assert_eq!(c.capped_level(BuiltinModel::Sphere, 64, false), 8);
    assert_eq!(c.capped_level(BuiltinModel::Sphere, 64, true), 2);
    assert!(c.capped_level(BuiltinModel::Cylinder, 64, false) < 20);
}

#[test]
fn failures_are_named_and_a_clean_report_has_none() {
    let growth = MemoryGrowth {
        floors: Some((100, 101)),
        end_to_end: Growth { rss_trimmed: Some(9.0), ..Default::default() },
        judged: "heap".into(),
        checked: true,
        limit_percent: GROWTH_LIMIT_PERCENT,
        ..Default::default()
    };
    let edit = ShaderEditReport {
        frame: 10,
        file: "shading.wgsl".into(),
        breakage: "type error".into(),
        edit_invalid: true,
        reload_refused: true,
        frames_on_old_shaders: 4,
        blank_frames_on_old_shaders: 0,
        restored_frame: Some(14),
        restored_reload_ok: true,
    };
    let ok = SoakReport { memory_growth: growth.clone(), shader_edit: Some(edit.clone()), ..Default::default() };
    assert_eq!(ok.failures(), Vec::<String>::new());
    let errors = SoakReport { validation_errors: 2, error_samples: vec!["Validation Error".into()], ..ok.clone() };
    assert!(errors.failures()[0].contains("2 wgpu validation error"));
    let grown = MemoryGrowth { floors: Some((1000, 1055)), ..growth.clone() };
    let leaky = SoakReport { memory_growth: grown.clone(), ..ok.clone() };
    assert!(leaky.failures()[0].contains("grew 5.50 %"), "{:?}", leaky.failures());
    let objects = Growth { gpu_objects: Some(5.5), ..Default::default() };
    let spawning = MemoryGrowth { floor_to_floor: objects, ..growth.clone() };
    let spawning = SoakReport { memory_growth: spawning, ..ok.clone() };
    assert!(spawning.failures()[0].contains("live objects grew 5.50 %"), "{:?}", spawning.failures());
    // Too short a run to judge: reported, not failed.
    let short = SoakReport { memory_growth: MemoryGrowth { checked: false, ..grown }, ..ok.clone() };
    assert!(short.failures().is_empty());
    let taken = SoakReport { shader_edit: Some(ShaderEditReport { reload_refused: false, ..edit }), ..ok.clone() };
    assert!(taken.failures()[0].contains("took the broken shading.wgsl"));
    let blank = SoakReport { blank_frames: vec![7], ..ok };
    assert!(blank.failures()[0].contains("[7]"));
    assert!(blank.summary().contains("FAILED"));
}

#[test]
fn proc_readings_parse() {
    if cfg!(target_os = "linux") {
        assert!(proc_status_bytes("VmRSS:").unwrap() > 1 << 20);
        let f = os_page_faults().unwrap();
        assert!(f.minor > 0);
        assert!(trimmed_rss().unwrap() > 1 << 20);
    }
    if cfg!(all(target_os = "linux", target_env = "gnu")) {
        let before = heap_in_use().unwrap();
        let block = std::hint::black_box(vec![1u8; 256 << 20]);
        // Other tests allocate and free beside this one: a margin of 128 MiB.
        assert!(heap_in_use().unwrap() >= before + (128 << 20), "a 256 MiB block is in use");
        drop(block);
    }
}
