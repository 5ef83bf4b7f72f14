//! The command line: `tessera view` (the default), `tessera render`, `bench`, `bake`,
//! `gen-assets`, `soak`.
//! Every failure is one `error:` line on stderr and exit code 2.

mod bake;
mod bench;
mod gallery;
mod generate;
mod pattern;
mod render;
mod scene_args;
mod soak;
mod values;
mod view;

pub use bake::BakeArgs;
pub use bench::BenchArgs;
pub use gallery::GalleryArgs;
pub use generate::{GenAssetsArgs, GenImageArgs};
pub use pattern::PatternArgs;
pub use render::RenderArgs;
pub use scene_args::SceneArgs;
pub use soak::SoakArgs;
pub use view::ViewArgs;

use clap::{Parser, Subcommand};

/// Exit code for every error: bad input, a missing GPU, a failed render.
pub const EXIT_ERROR: i32 = 2;

#[derive(Parser, Debug)]
#[command(name = "tessera", version, args_conflicts_with_subcommands = true, about = "Blinn-Phong, normal mapping and displacement on wgpu: a viewer, a headless renderer and a benchmark", long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Options of `view`, which runs when no subcommand is given.
    #[command(flatten)]
    pub view: ViewArgs,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Open the viewer window (the default).
    View(ViewArgs),
    /// Render one frame headless to a PNG, from the fixed default camera.
    Render(RenderArgs),
    /// Reproduce the thesis' Table 7.1 headless: fps of normal mapping and displacement at
    /// levels 1, 32 and 64 on the three test models, beside the thesis' own figures.
    Bench(BenchArgs),
    /// Write the bundled models and materials again from their procedural generators.
    GenAssets(GenAssetsArgs),
    /// Write a large test image (an RGB PNG, row by row) for `bake`: gradients, a grid every
    /// 128 and 1024 texels, fine noise.
    GenImage(GenImageArgs),
    /// Cut an image, a material or the procedural rock into a `.tvt` page file (every mip, in
    /// bordered 128² pages); `--material NAME.tvt` then loads it.
    Bake(BakeArgs),
    /// Run the renderer offscreen along a seeded random path and report what it survived.
    ///
    /// Every frame moves the camera; every few frames the technique, the tessellation level
    /// and the target size change; every so often another model or material is loaded; each
    /// scene reads its material through a 16-slot virtual texture, which the view overfills;
    /// halfway, a broken edit lands in a temporary copy of the shaders, and its
    /// reload must be refused while frames go on with the old shaders. The report gives wgpu
    /// validation errors, memory (resident, the C heap, and what tessera holds: its Rust heap
    /// and device memory) at frame 100, every 50 frames after it and at the end, the device's
    /// live objects, GPU texture and buffer bytes, frames per second and page faults.
    ///
    /// Exits 2 on any wgpu validation error, a blank frame, a broken shader edit that the
    /// reload took, or, in runs of 200 frames or more, what tessera holds or the device's live
    /// objects growing more than 5 % from the first third of the readings (from frame 100) to
    /// the last, lowest reading against lowest reading (shorter runs report the growth without
    /// judging it). Runs under 24 frames skip the shader edit.
    Soak(SoakArgs),
    /// Print one patch's tessellation as OpenGL makes it (point and triangle counts), and
    /// draw it as SVG, as the GL specification's figures do.
    Pattern(PatternArgs),
    /// One PNG of every lighting model × surface-detail technique for one model and material:
    /// a row per lighting model, a column per technique, each cell labelled with its names and
    /// the GPU time of its frame.
    Gallery(GalleryArgs),
}

/// clap's message as one line: its first line names the problem, and where that line ends in
/// a colon ("the following required arguments were not provided:"), the lines up to the next
/// blank one name the arguments.
fn one_line(text: &str) -> String {
    let mut lines = text.lines().skip_while(|l| l.trim().is_empty());
    let Some(first) = lines.next() else { return "error: bad arguments".into() };
    if !first.trim_end().ends_with(':') {
        return first.to_string();
    }
    let rest: Vec<&str> = lines.take_while(|l| !l.trim().is_empty()).map(str::trim).collect();
    format!("{} {}", first.trim_end(), rest.join(", "))
}

/// Parses the command line, runs it and returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return 0;
        }
        Err(e) => {
            eprintln!("{}", one_line(&e.render().to_string()));
            return EXIT_ERROR;
        }
    };
    let scene = match &cli.command {
        None => Some(&cli.view.scene),
        Some(Command::View(args)) => Some(&args.scene),
        Some(Command::Render(args)) => Some(&args.scene),
        _ => None,
    };
    if let Some(Err(e)) = scene.map(SceneArgs::light_set) {
        eprintln!("error: {e}");
        return EXIT_ERROR;
    }
    let result = match cli.command {
        None => crate::app::run(cli.view.options()),
        Some(Command::View(args)) => crate::app::run(args.options()),
        Some(Command::Render(args)) => args.run(),
        Some(Command::Bench(args)) => crate::bench::run(&args.options()).map(|_| ()),
        Some(Command::Bake(args)) => crate::bake::run(&args.options()),
        Some(Command::Soak(args)) => args.run(),
        Some(Command::Pattern(args)) => args.run(),
        Some(Command::Gallery(args)) => crate::gallery::run(&args.options()).map(|_| ()),
        Some(Command::GenImage(args)) => args.run(),
        Some(Command::GenAssets(args)) => crate::assets::generate_all(&args.out, args.size, args.force).map(|files| {
            println!("wrote {} files under {}", files.len(), args.out.display());
        }),
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            EXIT_ERROR
        }
    }
}
