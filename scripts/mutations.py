#!/usr/bin/env python3
"""The mutation check: one-line breakages of the shaders and of the renderer, each applied alone,
and the tests that should catch it run against it. Every mutation must be caught.

    python3 scripts/mutations.py                  # every mutation, release build
    python3 scripts/mutations.py --quick          # the five CI runs (debug build)
    python3 scripts/mutations.py NAME [NAME ...]  # only these

A shader mutation is written into a copy of shaders/ that the test harness renders with
(TESSERA_TEST_SHADER_DIR), so it needs no rebuild; a Rust mutation is applied to the source in
place, built, and always put back. Before the mutations, each test they use runs unmutated and
must pass (--no-baseline skips that where the suite has just passed). One line per mutation,
then the total; the exit code is 1 unless every mutation was caught.
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@dataclass
class Mutation:
    name: str
    # A path under the repository: shaders/... (no rebuild) or src/... (rebuilt).
    file: str
    # Replaced once; it must occur exactly once in the file.
    old: str
    new: str
    # The integration test binary and the test name filter that must fail.
    test: str
    filter: str


MUTATIONS = [
    Mutation("the normal map ignored", "shaders/varyings.wgsl",
             "return safe_normalize(tbn * (t.normal * 2.0 - 1.0));", "return safe_normalize(tbn[2]);",
             "frames", "every_model_and_technique_matches_its_reference"),
    Mutation("Blinn-Phong's specular term dropped", "shaders/lighting/blinn_phong.wgsl",
             "return n_dot_l * p.albedo + spec * p.specular;", "return n_dot_l * p.albedo + 0.0 * spec * p.specular;",
             "lighting", "a_rendered_cube_face_is_each_models_formula_within_2_of_255"),
    Mutation("the LOD bias doubled on direct colour", "shaders/material_direct.wgsl",
             "t.color = textureSampleBias(color_map, material_sampler, uv, frame.lod_bias).rgb;",
             "t.color = textureSampleBias(color_map, material_sampler, uv, 2.0 * frame.lod_bias).rgb;",
             "virtual_texture", "a_view_larger_than_the_cache_raises_the_lod_bias"),
    Mutation("the parallax march's depth halved", "shaders/parallax_march.wgsl",
             "return frame.displace_ratio * frame.bump_factor;", "return 0.5 * frame.displace_ratio * frame.bump_factor;",
             "parallax", "a_step_hides_the_ground_behind_it_as_its_height_projects"),
    Mutation("the parallax ray's step count halved", "shaders/parallax_march.wgsl",
             "let n = clamp(steps, 1.0, f32(PARALLAX_MAX_STEPS));",
             "let n = clamp(0.5 * steps, 1.0, f32(PARALLAX_MAX_STEPS));",
             "parallax", "steep_parallax_takes_as_many_steps_as_the_view_asks"),
    Mutation("the patch culling test inverted", "shaders/tess_adaptive.wgsl",
             "return !outside_frustum(p) &&", "return outside_frustum(p) &&",
             "adaptive", "culling_drops_patches_and_changes_no_pixel"),
    Mutation("the page table read one level too coarse", "shaders/material_vt.wgsl",
             "    let level = u32(l.x);\n    let page = vt_page(uv, level);",
             "    let level = u32(l.x) + 1u;\n    let page = vt_page(uv, level);",
             "virtual_texture", "every_model_and_technique_matches_the_direct_render_once_settled"),
    Mutation("the main pass's page request dropped", "shaders/material_vt.wgsl",
             "page_requests[vt_request_slot] = PageRequest(word, vt.feedback_id);",
             "page_requests[vt_request_slot] = PageRequest(0u * word, vt.feedback_id);",
             "virtual_texture", "every_model_and_technique_matches_the_direct_render_once_settled"),
    Mutation("displacement's height read two mips too coarse", "shaders/techniques/displacement.wgsl",
             "let mip = max(d.log2_uv_step + log2(max(size.x, size.y)), 0.0);",
             "let mip = max(d.log2_uv_step + log2(max(size.x, size.y)) + 2.0, 0.0);",
             "displacement", "displacement_matches_its_references"),
    Mutation("the general tessellator's half of the points rounded down", "shaders/tess_general_core.wgsl",
             "f.half_points = ceil_h >> FRACTION_BITS;", "f.half_points = floor_h >> FRACTION_BITS;",
             "general_pattern", ""),
    Mutation("the visibility buffer shaded with the mesh normal", "shaders/visibility.wgsl",
             "shade(surface_point(in.world_pos, bump_normal_grad(in, g[0], g[1]), t))",
             "shade(surface_point(in.world_pos, safe_normalize(in.normal), t))",
             "visibility", "every_model_draws_near_the_forward_path"),
    Mutation("the adaptive level ignoring --tess-pixels", "src/render/record/draw.rs",
             "uniforms.tess_per_length = pixels_per_length / settings.adaptive.pixels;",
             "uniforms.tess_per_length = pixels_per_length / crate::settings::DEFAULT_TESS_PIXELS;",
             "adaptive", "the_inner_level_follows_the_patch_area"),
    Mutation("watertight displacement ignored", "src/render/tess/displacement.rs",
             "let watertight = u32::from(watertight);", "let watertight = u32::from(watertight && false);",
             "displacement", "displaced_meshes_are_watertight"),
    Mutation("the DirectX normal map's green not flipped", "src/scene/material.rs",
             "        map.flip_green();\n", "        let _ = &mut map;\n",
             "frames", "a_directx_normal_map_draws_as_its_opengl_twin"),
    Mutation("OBJ's v not flipped", "src/scene/mesh.rs",
             "v.uv[1] = 1.0 - v.uv[1];", "v.uv[1] = 0.0 + v.uv[1];",
             "frames", "every_model_and_technique_matches_its_reference"),
    Mutation("back-face culling culls the front", "src/render/base/pipeline.rs",
             "cull_mode: (cull && !line_list).then_some(wgpu::Face::Back),",
             "cull_mode: (cull && !line_list).then_some(wgpu::Face::Front),",
             "frames", "back_face_culling_hides_the_inside"),
    Mutation("colour maps uploaded as linear", "src/render/materials/direct.rs",
             "MapKind::Color => wgpu::TextureFormat::Rgba8UnormSrgb,", "MapKind::Color => wgpu::TextureFormat::Rgba8Unorm,",
             "frames", "colour_is_decoded_and_encoded_as_srgb"),
]

# What CI runs: four shader mutations (no rebuild) and one of the renderer's Rust.
QUICK = [
    "the normal map ignored",
    "the patch culling test inverted",
    "the main pass's page request dropped",
    "the general tessellator's half of the points rounded down",
    "back-face culling culls the front",
]


def cargo_test(m: Mutation, release: bool, env: dict, quiet_build: bool = False) -> subprocess.CompletedProcess:
    cmd = ["cargo", "test", "--locked", "--test", m.test]
    if release:
        cmd.insert(2, "--release")
    cmd += ["--", m.filter] if m.filter else []
    return subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)


def build(release: bool, tests: list[str]) -> bool:
    cmd = ["cargo", "test", "--locked", "--no-run"] + [a for t in tests for a in ("--test", t)]
    if release:
        cmd.insert(2, "--release")
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True).returncode == 0


def replace_once(text: str, m: Mutation) -> str:
    count = text.count(m.old)
    if count != 1:
        raise SystemExit(f"error: {m.file}: the text of \"{m.name}\" occurs {count} times, not once")
    return text.replace(m.old, m.new)


def run_shader_mutation(m: Mutation, release: bool) -> tuple[bool, str]:
    with tempfile.TemporaryDirectory(prefix="tessera-mutation-") as tmp:
        folder = os.path.join(tmp, "shaders")
        shutil.copytree(os.path.join(ROOT, "shaders"), folder)
        path = os.path.join(folder, os.path.relpath(m.file, "shaders"))
        with open(path) as f:
            text = f.read()
        with open(path, "w") as f:
            f.write(replace_once(text, m))
        env = dict(os.environ, TESSERA_TEST_SHADER_DIR=folder)
        r = cargo_test(m, release, env)
        return r.returncode != 0, r.stdout + r.stderr


def run_rust_mutation(m: Mutation, release: bool) -> tuple[bool, str]:
    path = os.path.join(ROOT, m.file)
    with open(path) as f:
        original = f.read()
    try:
        with open(path, "w") as f:
            f.write(replace_once(original, m))
        if not build(release, [m.test]):
            return False, "the mutated source did not build"
        r = cargo_test(m, release, dict(os.environ))
        return r.returncode != 0, r.stdout + r.stderr
    finally:
        with open(path, "w") as f:
            f.write(original)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="only the mutations of these names")
    ap.add_argument("--quick", action="store_true", help="the five that CI runs, in a debug build")
    ap.add_argument("--debug", action="store_true", help="the debug build (the default with --quick)")
    ap.add_argument("--no-baseline", action="store_true", help="skip the unmutated runs")
    args = ap.parse_args()
    chosen = [m for m in MUTATIONS if (not args.quick or m.name in QUICK) and (not args.names or m.name in args.names)]
    unknown = set(args.names) - {m.name for m in MUTATIONS}
    if unknown:
        print(f"error: no mutation named {sorted(unknown)[0]!r}", file=sys.stderr)
        return 2
    release = not (args.quick or args.debug)
    for m in chosen:
        with open(os.path.join(ROOT, m.file)) as f:
            replace_once(f.read(), m)
    if not build(release, sorted({m.test for m in chosen})):
        print("error: the tests do not build unmutated", file=sys.stderr)
        return 2
    if not args.no_baseline:
        # Unmutated, each test passes; a shader mutation's test also passes on an unmutated copy
        # of the folder, so that what fails under a mutation is the mutation.
        for test, filter_, shaders in sorted({(m.test, m.filter, m.file.startswith("shaders/")) for m in chosen}):
            unmutated = Mutation("unmutated", "", "", "", test, filter_)
            with tempfile.TemporaryDirectory(prefix="tessera-mutation-") as tmp:
                env = dict(os.environ)
                if shaders:
                    shutil.copytree(os.path.join(ROOT, "shaders"), os.path.join(tmp, "shaders"))
                    env["TESSERA_TEST_SHADER_DIR"] = os.path.join(tmp, "shaders")
                r = cargo_test(unmutated, release, env)
            if r.returncode != 0:
                print(f"error: unmutated, `{test} {filter_}` fails already", file=sys.stderr)
                print(r.stdout[-3000:] + r.stderr[-3000:], file=sys.stderr)
                return 2
    caught = 0
    # Shader mutations first: they reuse the unmutated build, which each Rust one replaces.
    chosen.sort(key=lambda m: not m.file.startswith("shaders/"))
    for m in chosen:
        start = time.monotonic()
        run = run_shader_mutation if m.file.startswith("shaders/") else run_rust_mutation
        was_caught, output = run(m, release)
        caught += was_caught
        where = f"{m.test}{' ' + m.filter if m.filter else ''}"
        verdict = "caught" if was_caught else "MISSED"
        print(f"{verdict:6}  {m.name}  ({m.file}; {where}; {time.monotonic() - start:.0f} s)", flush=True)
        if not was_caught:
            print("\n".join(output.strip().splitlines()[-15:]), file=sys.stderr)
    print(f"{caught} of {len(chosen)} mutations caught")
    return 0 if caught == len(chosen) else 1


if __name__ == "__main__":
    sys.exit(main())
