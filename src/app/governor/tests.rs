use super::*;

/// A scene's frame time at the settings and render scale the governor applies: a part that
/// goes with the pixels drawn, and a part per triangle, where the triangles are
/// `wanted_at_1px` over the squared segment, within the budget.
struct SlowScene {
    fixed_ms: f32,
    ms_per_triangle: f32,
    wanted_at_1px: f32,
    /// Triangles go as pixels a segment to the minus this: 2 where they fill the view.
    falloff: f32,
}

impl SlowScene {
    fn triangles(&self, s: &RenderSettings) -> f32 {
        (self.wanted_at_1px / s.adaptive.pixels.powf(self.falloff)).min(s.adaptive.budget as f32)
    }

    fn frame_ms(&self, s: &RenderSettings, scale: f32) -> f32 {
        self.fixed_ms * scale * scale + self.triangles(s) * self.ms_per_triangle
    }
}

/// One frame of `scene` under `g`, times `noise`; returns its time.
fn frame(g: &mut Governor, scene: &SlowScene, user: &RenderSettings, noise: f32) -> f32 {
    let s = g.apply(user);
    let ms = scene.frame_ms(&s, g.choice(user).scale) * noise;
    g.observe(ms, user, FrameKind { adaptive: true, budget_full: scene.triangles(&s) >= s.adaptive.budget as f32 });
    ms
}

/// Runs `frames` frames; returns each frame's time and the choice after it.
fn run(g: &mut Governor, scene: &SlowScene, user: &RenderSettings, frames: usize) -> Vec<(f32, Choice)> {
    (0..frames).map(|_| (frame(g, scene, user, 1.0), g.choice(user))).collect()
}

fn settled(ms: f32, target: f32) -> bool {
    ms <= SLOW * target
}

#[test]
fn a_slow_scene_comes_within_the_target_in_under_three_seconds_of_frames() {
    let user = RenderSettings::default();
    // Four times the 100 ms target at the user's 0.75 px a segment.
    let scene = SlowScene { fixed_ms: 20.0, ms_per_triangle: 0.0005, wanted_at_1px: 430_000.0, falloff: 2.0 };
    assert!(scene.frame_ms(&user, 1.0) > 3.5 * 100.0);
    let mut g = Governor::new(100.0).unwrap();
    let frames = run(&mut g, &scene, &user, 60);
    let mut elapsed = 0.0;
    let at = frames.iter().position(|(ms, _)| {
        elapsed += ms;
        settled(*ms, 100.0)
    });
    let at = at.expect("never within the target");
    assert!(elapsed < 3000.0, "within the target after {elapsed} ms of frames ({at} frames)");
    // And it stays there: no frame after it is slow again.
    assert!(frames[at..].iter().all(|(ms, _)| settled(*ms, 100.0)), "{frames:?}");
}

#[test]
fn under_noise_a_refining_step_never_makes_a_frame_slow_and_nothing_swings_back_and_forth() {
    let user = RenderSettings::default();
    let slow = SlowScene { fixed_ms: 20.0, ms_per_triangle: 0.0005, wanted_at_1px: 430_000.0, falloff: 2.0 };
    let mut g = Governor::new(100.0).unwrap();
    run(&mut g, &slow, &user, 40);
    // The same view made cheaper, so that the choice runs at half the target: room to refine.
    let k = 50.0 / slow.frame_ms(&g.apply(&user), g.choice(&user).scale);
    let roomy = SlowScene { fixed_ms: slow.fixed_ms * k, ms_per_triangle: slow.ms_per_triangle * k, ..slow };
    let (mut changes, mut slowest) = (0, 0.0f32);
    for i in 0..300 {
        // ±15 % of noise on every frame, in a fixed pattern.
        let noise = 1.0 + 0.15 * ((i * 7919 % 13) as f32 / 6.0 - 1.0);
        let before = g.choice(&user);
        slowest = slowest.max(frame(&mut g, &roomy, &user, noise));
        changes += u32::from(g.choice(&user) != before);
    }
    assert!(slowest <= SLOW * 100.0, "a frame of {slowest} ms after refining");
    assert!((1..=3).contains(&changes), "{changes} changes");
}

#[test]
fn it_comes_back_to_the_user_s_settings_when_there_is_room_and_never_finer() {
    let user = RenderSettings::default();
    let slow = SlowScene { fixed_ms: 20.0, ms_per_triangle: 0.0005, wanted_at_1px: 430_000.0, falloff: 2.0 };
    let mut g = Governor::new(100.0).unwrap();
    run(&mut g, &slow, &user, 40);
    assert!(g.choice(&user).pixels > 1.5 * user.adaptive.pixels, "{:?}", g.choice(&user));
    // The camera turns to a view of a sixteenth of the triangles.
    let light = SlowScene { wanted_at_1px: slow.wanted_at_1px / 16.0, ..slow };
    let frames = run(&mut g, &light, &user, 200);
    assert_eq!(frames.last().unwrap().1.pixels, user.adaptive.pixels);
    assert!(frames.iter().all(|(_, c)| c.pixels >= user.adaptive.pixels && c.budget_share <= 1.0));
    assert!(frames.iter().all(|(ms, _)| settled(*ms, 100.0)), "{frames:?}");
    assert_eq!(g.describe(&user), "full quality (target 100 ms)");
}

#[test]
fn past_the_coarsest_segment_it_lowers_the_budget_and_holding_keeps_the_choice() {
    let user = RenderSettings::default();
    // Slow at any segment length: the triangles it wants fill any budget.
    let scene = SlowScene { fixed_ms: 20.0, ms_per_triangle: 0.001, wanted_at_1px: 1e12, falloff: 2.0 };
    let mut g = Governor::new(100.0).unwrap();
    let frames = run(&mut g, &scene, &user, 60);
    let c = frames.last().unwrap().1;
    assert_eq!(c.pixels, MAX_PIXELS);
    assert!(c.budget_share < 1.0, "{c:?}");
    assert!(g.describe(&user).starts_with("adaptive 16.0 px a segment, budget"), "{}", g.describe(&user));
    g.hold = true;
    let held = g.choice(&user);
    run(&mut g, &SlowScene { wanted_at_1px: 1.0, ..scene }, &user, 50);
    assert_eq!(g.choice(&user), held);
    assert!(g.describe(&user).ends_with("held)"));
}

#[test]
fn where_triangles_are_not_the_cost_it_lowers_the_render_scale_and_not_the_budget() {
    let user = RenderSettings::default();
    // A frame that costs 800 ms of fill whatever the tessellation: only the scale helps.
    let scene = SlowScene { fixed_ms: 800.0, ms_per_triangle: 0.0, wanted_at_1px: 1000.0, falloff: 2.0 };
    let mut g = Governor::new(100.0).unwrap();
    let frames = run(&mut g, &scene, &user, 60);
    let c = frames.last().unwrap().1;
    assert_eq!((c.pixels, c.budget_share), (MAX_PIXELS, 1.0), "{c:?}");
    assert!(c.scale < 0.45 && c.scale >= MIN_SCALE, "{c:?}");
    assert!(settled(frames.last().unwrap().0, 100.0), "{frames:?}");
    assert!(g.describe(&user).contains(", scale 0."), "{}", g.describe(&user));
}

#[test]
fn a_frame_without_adaptive_tessellation_goes_straight_to_the_render_scale() {
    let user = RenderSettings::default();
    let mut g = Governor::new(100.0).unwrap();
    for _ in 0..10 {
        let ms = 800.0 * g.choice(&user).scale.powi(2);
        g.observe(ms, &user, FrameKind::default());
    }
    let c = g.choice(&user);
    assert_eq!((c.pixels, c.budget_share), (user.adaptive.pixels, 1.0), "{c:?}");
    assert!(c.scale < 0.45, "{c:?}");
    assert!(g.describe(&user).starts_with("scale 0."), "{}", g.describe(&user));
}

#[test]
fn a_target_of_zero_is_no_governor() {
    assert!(Governor::new(0.0).is_none());
}

/// Triangles that fall only as the segment's length (many patches at their least level, as
/// the sphere's at 320×240): the first step, which assumes the square, falls short; the next
/// takes the measured answer and lands near the target, well under the slow bar.
#[test]
fn a_scene_that_answers_less_than_the_square_is_met_in_two_steps() {
    let user = RenderSettings::default();
    let scene = SlowScene { fixed_ms: 5.0, ms_per_triangle: 0.0075, wanted_at_1px: 125_000.0, falloff: 1.08 };
    let mut g = Governor::new(400.0).unwrap();
    let frames = run(&mut g, &scene, &user, 12);
    let at = frames.iter().position(|(ms, _)| settled(*ms, 400.0)).expect("never within the target");
    let coarsenings = frames[..at].windows(2).filter(|w| w[0].1 != w[1].1).count();
    assert!(coarsenings <= 2, "{coarsenings} steps: {frames:?}");
    assert!(frames[at..].iter().all(|(ms, _)| *ms < 1.1 * 400.0), "{frames:?}");
}
