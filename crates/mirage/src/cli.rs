//! The `mirage` command line, for the stock binary and for a program that extends the registry
//! with its own node kinds (`main_with`). Exit codes: 0 ok, 1 the user's input is at fault, 2 the
//! environment or an internal error.

use clap::{Parser, Subcommand};
use std::sync::Arc;
use crate::backend::{Backend, BackendChoice, Backends};
use crate::testing::{collect_test_files, run_test_file};
use crate::{MirageError, Override, Registry, load_graph};
use mirage_graph::Limits;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

#[derive(Parser)]
#[command(name = "mirage", version, about = "Render-graph compositing on wgpu and on the CPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// What `run` and `watch` run, where and with what changed.
#[derive(clap::Args)]
struct RunTarget {
    /// The graph file (RON).
    graph: PathBuf,
    /// cpu, gpu, or auto (a hardware GPU if there is one, else the CPU backend).
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendChoice,
    /// Directory for the output files.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Override a parameter: NODE.PARAM=VALUE (RON syntax). Repeatable.
    #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
    set: Vec<Override>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a graph and write its outputs.
    Run {
        #[command(flatten)]
        target: RunTarget,
        /// Run every step on its own: no fused passes (the results are the same, bit for bit).
        #[arg(long)]
        unfused: bool,
        /// The frame's time in seconds: where the scene's moving objects and lights are (an
        /// accumulation's shutter opens and closes relative to it). Default 0.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, conflicts_with = "frames")]
        time: f32,
        /// Render frames A to B, both included (or one frame N): each at time frame / fps, its
        /// files named by the output's `#` run (`beauty.####.png`) or with `.####` before the
        /// extension. A frame whose files all exist is complete and skipped.
        #[arg(long, value_name = "A..B", allow_hyphen_values = true, group = "sequence")]
        frames: Option<crate::frames::FrameRange>,
        /// Frames per second of `--frames`.
        #[arg(long, default_value_t = 24.0, requires = "frames")]
        fps: f64,
        /// With `--frames`: every output's file name for a frame, `{name}` its file name without
        /// the extension, `{ext}` the extension, the last run of `#` the frame number (default:
        /// the output's own `#` run, or `{name}.####.{ext}`).
        #[arg(long, value_name = "PATTERN", requires = "frames")]
        frame_pattern: Option<String>,
        /// Render the frames of `--frames` (or the partial of `--partial`) even where complete.
        #[arg(long, requires = "sequence")]
        force: bool,
        /// With `--partial`: only subframes A to B (both included, from 0) of every Accumulate.
        #[arg(long, value_name = "A..B", requires = "partial", conflicts_with_all = ["frames", "time"])]
        subframes: Option<crate::frames::FrameRange>,
        /// Write the partial sums of `--subframes` into DIR (for `mirage merge`) instead of the
        /// graph's outputs.
        #[arg(long, value_name = "DIR", requires = "subframes", group = "sequence")]
        partial: Option<PathBuf>,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Run a graph, then again whenever it or a file it reads changes (its scene, images, WGSL
    /// plugins), until interrupted: for writing pipeline files. A failed run says why and the
    /// watch goes on.
    Watch {
        #[command(flatten)]
        target: RunTarget,
        /// The frame's time in seconds.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        time: f32,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Add up the partials of one split accumulation (`mirage run --subframes A..B --partial DIR`)
    /// and finish the graph from them: the same outputs as the unsplit run.
    Merge {
        /// The partials' folders: together every subframe exactly once.
        #[arg(required = true)]
        partials: Vec<PathBuf>,
        /// cpu, gpu, or auto: where the graph is finished from the merged accumulations.
        #[arg(long, value_enum, default_value = "auto")]
        backend: BackendChoice,
        /// Directory for the output files.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Validate graph files (or the graphs of graph tests) without running them.
    Check {
        /// The graph files to check.
        #[arg(required = true)]
        graphs: Vec<PathBuf>,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Print the compiled plan: order, culled nodes, resources, memory, subframe regions.
    Plan {
        /// The graph file (RON).
        graph: PathBuf,
        /// The plan as JSON.
        #[arg(long, conflicts_with_all = ["dot", "svg"])]
        json: bool,
        /// Graphviz DOT of the graph, culled nodes dashed, fused passes boxed.
        #[arg(long, conflicts_with = "svg")]
        dot: bool,
        /// The same picture laid out as SVG, with no Graphviz needed.
        #[arg(long)]
        svg: bool,
        /// Override a parameter: NODE.PARAM=VALUE (RON syntax). Repeatable.
        #[arg(long = "set", value_name = "NODE.PARAM=VALUE")]
        set: Vec<Override>,
        /// Show the plan with every step on its own: no fused passes (the results are the same, bit for bit).
        #[arg(long)]
        unfused: bool,
        #[command(flatten)]
        input: InputArgs,
    },
    /// The reference of every node kind: ports, parameters, defaults, ranges.
    Nodes {
        /// As Markdown tables (the reference as a document).
        #[arg(long)]
        markdown: bool,
        /// Also the WGSL node kinds of this manifest or folder of them. Repeatable.
        #[arg(long = "plugins", value_name = "PATH")]
        plugins: Vec<PathBuf>,
    },
    /// Error metrics between two images, in linear light.
    Compare {
        /// The first image (PNG, JPEG, EXR or HDR).
        a: PathBuf,
        /// The second image, of the same size.
        b: PathBuf,
        /// As one JSON object: rmse, max_abs, psnr (null for identical images), identical,
        /// non_finite, flip_mean.
        #[arg(long)]
        json: bool,
    },
    /// Time a graph: median of repeated runs of the prepared plan on each backend, side by side.
    /// With `--report DIR` instead of a graph: every chart, its data and the examples, in an
    /// HTML report.
    Bench {
        /// The graph file to time.
        #[arg(required_unless_present = "report")]
        graph: Option<PathBuf>,
        /// Write the speed-against-accuracy report into DIR: every `mirage chart` (SVG), their
        /// series (results.json, results.csv), the example graphs in graphs/ rendered on the CPU,
        /// and index.html showing them.
        #[arg(long, value_name = "DIR", conflicts_with = "graph")]
        report: Option<PathBuf>,
        /// With `--report`: leave out the slowest chart (envmap's error against time).
        #[arg(long, requires = "report")]
        quick: bool,
        /// With `--report`: only this chart (repeatable; default every chart).
        #[arg(long, value_enum, requires = "report")]
        only: Vec<ChartKind>,
        /// Timed runs per backend (after one warm-up run; each run overwrites the outputs of the
        /// last, the steady state).
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
        runs: u32,
        /// Backends to time (default: both).
        #[arg(long, value_enum)]
        backend: Vec<BackendChoice>,
        /// Also print the time of each step (or fused pass) and the bytes it moves against a
        /// memcpy measured in the same run (CPU: wall time; GPU: timestamp queries where the
        /// adapter has them, else per submission).
        #[arg(long)]
        steps: bool,
        /// Run every step on its own: no fused passes (the results are the same, bit for bit).
        #[arg(long)]
        unfused: bool,
        #[command(flatten)]
        input: InputArgs,
    },
    /// Draw a chart as SVG: `fog` (f against distance for the three modes), `vertex-fog`
    /// (per-vertex against per-pixel fog error as the mesh gets finer), `accum-patterns`
    /// (edge anti-aliasing error against the exact coverage per jitter pattern and N, with the
    /// floor N samples cannot beat), `accum-precision` (accumulation buffer precision against
    /// N), `envmap` (a mirror ball's reflection error against frame time per layout, resolution
    /// and backend), `envmap-parallax` (the environment-mapped mirror against a ray-traced one
    /// as a second ball approaches), `sphere-texgen` (per-vertex against per-pixel sphere
    /// mapping as the mesh gets finer), `bump`, `bump-time`, `blend-time`, `oit-depth` (see the
    /// README), `scaling` (frame time against resolution and subframes, per backend),
    /// `accum-time` (edge anti-aliasing error against frame time per pattern and backend),
    /// `framework` (compile and frame time against node count), `fog-time` (per-vertex fog's
    /// error against frame time). A PNG of the chart is written beside the SVG.
    Chart {
        /// Which chart.
        #[arg(value_enum)]
        chart: ChartKind,
        /// The SVG file to write (default: CHART.svg).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run headless graph tests (default: tests/graphs and graphs).
    Test {
        /// Test files or folders of them (default: tests/graphs and graphs).
        paths: Vec<PathBuf>,
        /// Write missing or changed goldens from the CPU backend.
        #[arg(long)]
        bless: bool,
        /// WGSL node manifests, or folders of them, whose kinds the tests' graphs may use.
        /// Repeatable.
        #[arg(long = "plugins", value_name = "PATH")]
        plugins: Vec<PathBuf>,
    },
}

/// What a graph file may ask of this machine.
#[derive(clap::Args)]
struct InputArgs {
    /// For graphs from elsewhere (a render farm's): read files only under the graph file's own
    /// directory and the directories `--allow-read` names (links and `..` resolved first).
    #[arg(long)]
    sandbox: bool,
    /// With `--sandbox`, a further directory the graph may read from. Repeatable.
    #[arg(long = "allow-read", value_name = "DIR", requires = "sandbox")]
    allow_read: Vec<PathBuf>,
    /// Set a limit on what the graph may ask for, checked before anything is allocated:
    /// `memory` (bytes of images a plan may hold, default 8Gi), `work` (pixel evaluations a
    /// frame may take: each step's pixels times the subframes it runs for, default 128Gi),
    /// `image-pixels` (pixels an image file may decode to, default 64Mi), `triangles` (a scene's
    /// triangles together, default 16Mi). Values may end in Ki, Mi, Gi or Ti. Repeatable.
    #[arg(long = "limit", value_name = "NAME=VALUE")]
    limit: Vec<LimitArg>,
    /// A WGSL node manifest, or a folder of them, whose kinds the graph may use (besides those
    /// its own `plugins: [...]` names). Repeatable.
    #[arg(long = "plugins", value_name = "PATH")]
    plugins: Vec<PathBuf>,
}

/// One `--limit NAME=VALUE`.
#[derive(Clone, Debug)]
struct LimitArg {
    name: LimitName,
    value: u64,
}

#[derive(Clone, Copy, Debug)]
enum LimitName {
    Memory,
    Work,
    ImagePixels,
    Triangles,
}

impl std::str::FromStr for LimitArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (name, value) = s.split_once('=').ok_or_else(|| format!("expected NAME=VALUE, not `{s}`"))?;
        let name = match name {
            "memory" => LimitName::Memory,
            "work" => LimitName::Work,
            "image-pixels" => LimitName::ImagePixels,
            "triangles" => LimitName::Triangles,
            other => return Err(format!("no limit `{other}`: expected memory, work, image-pixels or triangles")),
        };
        let (digits, scale) = [("Ti", 1u64 << 40), ("Gi", 1 << 30), ("Mi", 1 << 20), ("Ki", 1 << 10)]
            .iter()
            .find_map(|&(suffix, scale)| value.strip_suffix(suffix).map(|d| (d, scale)))
            .unwrap_or((value, 1));
        let value = digits
            .parse::<u64>()
            .ok()
            .and_then(|v| v.checked_mul(scale))
            .ok_or_else(|| format!("`{value}` is not a whole number (optionally ending in Ki, Mi, Gi or Ti) that fits 64 bits"))?;
        Ok(LimitArg { name, value })
    }
}

impl InputArgs {
    /// The limits for the graph file at `graph`.
    fn limits(&self, graph: &Path) -> Result<Limits, MirageError> {
        let mut limits = Limits::default();
        if self.sandbox {
            let own = graph.parent().unwrap_or(Path::new(""));
            limits.inputs.read = mirage_core::ReadPolicy::sandbox(std::iter::once(own).chain(self.allow_read.iter().map(PathBuf::as_path))).map_err(MirageError::User)?;
        }
        for l in &self.limit {
            match l.name {
                LimitName::Memory => limits.max_bytes = l.value,
                LimitName::Work => limits.max_work = l.value,
                LimitName::ImagePixels => limits.inputs.image_pixels = l.value,
                LimitName::Triangles => limits.inputs.scene_triangles = l.value,
            }
        }
        Ok(limits)
    }

    /// The limits for `graph`, and `base` with the WGSL kinds of `--plugins` and of the graph's
    /// own `plugins`.
    fn prepare(&self, base: &Registry, graph: &Path) -> Result<(Limits, Registry), MirageError> {
        let limits = self.limits(graph)?;
        let registry = crate::registry_for(graph, base, &self.plugins, &limits)?;
        Ok((limits, registry))
    }
}

#[derive(Clone, Copy, PartialEq, clap::ValueEnum)]
enum ChartKind {
    Fog,
    VertexFog,
    AccumPatterns,
    AccumPrecision,
    Envmap,
    EnvmapParallax,
    SphereTexgen,
    Bump,
    BumpTime,
    BlendTime,
    OitDepth,
    Scaling,
    AccumTime,
    Framework,
    FogTime,
}

/// Opening a Vulkan instance makes Mesa probe for a Wayland display, and without
/// `XDG_RUNTIME_DIR` libwayland prints "error: XDG_RUNTIME_DIR is invalid or not set" on every
/// GPU probe, which reads like mirage's own error. mirage never opens a display, so where the
/// variable is unset it points it at a private folder of its own (the probe then finds no
/// display, quietly). Called first in `main`, before any thread exists.
fn quiet_display_probe() {
    #[cfg(unix)]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        // SAFETY: getuid cannot fail.
        let uid = unsafe { libc::getuid() };
        let dir = std::env::temp_dir().join(format!("mirage-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        // Only a folder of this user's, private to it (not one someone else made there first).
        if std::fs::symlink_metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid && m.mode() & 0o077 == 0) {
            // SAFETY: main has started no thread yet, so nothing reads the environment meanwhile.
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

/// The names `mirage chart` takes, as the command line spells them.
pub fn chart_names() -> Vec<String> {
    use clap::ValueEnum;
    ChartKind::value_variants().iter().filter_map(|c| c.to_possible_value()).map(|v| v.get_name().to_string()).collect()
}

/// Whether `args` (without the program name) is a command line `mirage` accepts, as far as its
/// syntax goes: the subcommand, its flags and their values. With `partial`, required arguments
/// may be left out (a mention of a subcommand, such as `mirage plan --dot`, in prose).
pub fn parse_command_line(args: &[&str], partial: bool) -> Result<(), String> {
    match Cli::try_parse_from(std::iter::once("mirage").chain(args.iter().copied())) {
        Ok(_) => Ok(()),
        Err(e) if partial && e.kind() == clap::error::ErrorKind::MissingRequiredArgument => Ok(()),
        Err(e) => Err(e.to_string()),
    }
}

/// Runs the command line (`std::env::args`) with the node kinds of `registry`: the stock binary
/// passes the built-ins; a plugin's one-line `main` passes them with its own registered.
pub fn main_with(registry: Registry) -> ExitCode {
    // Like other Unix tools, end quietly when the reader of our output goes away (`| head`)
    // instead of failing to print.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    quiet_display_probe();
    // A mistake on the command line is the user's (exit 1, as for a bad graph); help and
    // version requests are not mistakes.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() { ExitCode::from(1) } else { ExitCode::SUCCESS };
        }
    };
    match run(&registry, cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", for_stderr(&e));
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

/// An error as stderr shows it: located problems in colour on a terminal, unless `NO_COLOR` is
/// set (no-color.org) or the terminal is dumb.
fn for_stderr(e: &MirageError) -> String {
    if stderr_in_colour() { e.report_ansi() } else { e.report() }
}

fn stderr_in_colour() -> bool {
    use std::io::IsTerminal;
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()) && std::env::var("TERM").map_or(true, |t| t != "dumb")
}

/// Prints a loaded graph's warnings to stderr, as errors are printed.
fn print_warnings(loaded: &crate::Loaded) {
    if let Some(w) = loaded.warnings() {
        eprintln!("{}", if stderr_in_colour() { w.ansi() } else { w.plain() });
    }
}

fn run(registry: &Registry, command: Command) -> Result<(), MirageError> {
    match command {
        Command::Run { target: RunTarget { graph, backend, set, .. }, subframes: Some(range), partial: Some(dir), force, input, .. } => {
            let (limits, registry) = input.prepare(registry, &graph)?;
            let (backend, _) = Backend::select(backend, &registry)?;
            let m = crate::partial::run_partial(&registry, &graph, &set, &backend, range, &dir, force, &limits)?;
            eprintln!("partial sums of subframes {}..{} of {} written to {}", m.first, m.last, m.accumulations.iter().map(|(n, k)| format!("`{n}` ({k})")).collect::<Vec<_>>().join(", "), dir.display());
            Ok(())
        }
        Command::Watch { target: RunTarget { graph, backend, out, set }, time, input } => {
            let run = || {
                // The files to watch: those the graph reads, or at least the graph file itself.
                let mut files: std::collections::BTreeSet<PathBuf> = [std::path::absolute(&graph).unwrap_or_else(|_| graph.clone())].into();
                let result = input.prepare(registry, &graph).and_then(|(limits, registry)| {
                    let loaded = load_graph(&graph, &registry, &set, &limits)?;
                    files.extend(crate::watch::files_read(&loaded));
                    run_graph(&registry, &graph, backend, &out, &set, false, time, None, &limits)
                });
                match result {
                    Ok(()) => Ok(files),
                    Err(e) => Err((e, files)),
                }
            };
            crate::watch::watch(run, |e| eprintln!("{}", for_stderr(e)))
        }
        Command::Merge { partials, backend, out } => {
            let (backend, _) = Backend::select(backend, registry)?;
            for path in crate::partial::merge(registry, &partials, &out, &backend, &Limits::default())? {
                println!("{}", path.display());
            }
            Ok(())
        }
        Command::Run { target: RunTarget { graph, backend, out, set }, unfused, time, frames, fps, frame_pattern, force, input, .. } => {
            let (limits, registry) = input.prepare(registry, &graph)?;
            let names = frame_pattern.as_deref().map(crate::frames::FrameNames::pattern).transpose()?.unwrap_or_default();
            let frames = frames.map(|range| Frames { range, fps, force, names });
            run_graph(&registry, &graph, backend, &out, &set, unfused, time, frames, &limits)
        }
        Command::Check { graphs, input } => {
            // Each graph's errors are printed once, as it is checked; the result is a summary.
            let mut failed = Vec::new();
            for g in &graphs {
                // A graph test's graph is checked as a graph is.
                let checked = input.prepare(registry, g).and_then(|(limits, registry)| {
                    if crate::testing::is_graph_test(g) {
                        crate::testing::check_test(g, &registry)
                    } else {
                        load_graph(g, &registry, &[], &limits).map(|l| {
                            print_warnings(&l);
                            l.plan
                        })
                    }
                });
                match checked {
                    Ok(plan) => println!("ok: {} ({} steps, {} culled)", g.display(), plan.steps.len(), plan.culled.len()),
                    Err(e) if graphs.len() == 1 => return Err(e),
                    Err(e) => {
                        eprintln!("{}", for_stderr(&e));
                        failed.push(e);
                    }
                }
            }
            match failed.iter().map(MirageError::exit_code).max() {
                Some(code) => {
                    let summary = format!("{} of {} graphs are invalid", failed.len(), graphs.len());
                    Err(if code == 1 { MirageError::User(summary) } else { MirageError::Environment(summary) })
                }
                None => Ok(()),
            }
        }
        Command::Plan { graph, json, dot, svg, set, unfused, input } => {
            let (limits, registry) = input.prepare(registry, &graph)?;
            let mut loaded = load_graph(&graph, &registry, &set, &limits)?;
            if unfused {
                loaded.plan = Arc::new(loaded.plan.unfused());
            }
            if json {
                println!("{}", loaded.plan.to_json());
            } else if dot {
                print!("{}", mirage_graph::dot::to_dot(&loaded.graph, &loaded.plan));
            } else if svg {
                print!("{}", crate::plan_picture::plan_svg(&loaded.graph, &loaded.plan)?);
            } else {
                print!("{}", loaded.plan);
            }
            Ok(())
        }
        Command::Nodes { markdown, plugins } => {
            let registry = crate::plugins::with_plugins(registry, &plugins)?;
            print!("{}", crate::reference::node_reference(&registry.specs, markdown));
            Ok(())
        }
        Command::Compare { a, b, json } => compare(&a, &b, json),
        Command::Test { paths, bless, plugins } => {
            let registry = crate::plugins::with_plugins(registry, &plugins)?;
            test(registry, paths, bless)
        }
        Command::Bench { graph, report: Some(dir), quick, only, .. } if graph.is_none() => report(registry, &dir, quick, &only),
        Command::Bench { graph, runs, backend, steps, unfused, input, .. } => {
            let graph = graph.ok_or_else(|| MirageError::User("`mirage bench` needs a graph or --report DIR".into()))?;
            let (limits, registry) = input.prepare(registry, &graph)?;
            bench(&registry, &graph, runs as usize, &backend, steps, unfused, &limits)
        }
        Command::Chart { chart, out } => chart_command(&registry, chart, out),
    }
}

/// `--frames` and what goes with it.
struct Frames {
    range: crate::frames::FrameRange,
    fps: f64,
    force: bool,
    names: crate::frames::FrameNames,
}

#[allow(clippy::too_many_arguments)]
fn run_graph(registry: &Registry, graph: &Path, choice: BackendChoice, out: &Path, set: &[Override], unfused: bool, time: f32, frames: Option<Frames>, limits: &Limits) -> Result<(), MirageError> {
    if !time.is_finite() {
        return Err(MirageError::User(format!("--time must be a finite number of seconds, not {time}")));
    }
    if let Some(f) = &frames {
        crate::frames::frame_time(f.range.first, f.fps)?;
    }
    // Validate first (cheap, and the user's mistakes come before the machine's), then the output
    // directory, before anything renders.
    load_graph(graph, &registry, set, limits)?;
    crate::output::ensure_writable_dir(out)?;
    let (backend, note) = Backend::select(choice, registry)?;
    if let Some(note) = note {
        eprintln!("note: {note}");
    }
    eprintln!("running {} on the {}", graph.display(), backend.description());
    let limits = Limits { max_dimension: backend.limits().max_dimension.min(limits.max_dimension), ..limits.clone() };
    let mut loaded = load_graph(graph, &registry, set, &limits)?;
    print_warnings(&loaded);
    if unfused {
        loaded.plan = Arc::new(loaded.plan.unfused());
    }
    let mut execution = backend.prepare(loaded.plan.clone())?;
    let mut render = |time: f32, name: &dyn Fn(&str) -> String| -> Result<f64, MirageError> {
        let started = Instant::now();
        let bar = crate::progress::run_bar(&loaded.plan);
        let frame = mirage_core::SubframeContext { time, ..Default::default() };
        let images = execution.render_with_progress(&frame, |_, what| {
            bar.inc(1);
            bar.set_message(what.to_string());
        });
        bar.finish_and_clear();
        let images = images?;
        let elapsed = started.elapsed().as_secs_f64() * 1e3;
        for path in crate::output::write_outputs_named(&loaded.plan, &images, out, name)? {
            println!("{}", path.display());
        }
        Ok(elapsed)
    };
    let Some(frames) = frames else {
        let ms = render(time, &|file| file.to_string())?;
        eprintln!("{} steps ({} culled) in {ms:.1} ms", loaded.plan.steps.len(), loaded.plan.culled.len());
        return Ok(());
    };
    let names: Vec<String> = loaded.plan.outputs.iter().map(|o| o.file.clone()).collect();
    let mut summary = crate::frames::Summary::default();
    for frame in frames.range.frames() {
        let files = frames.names.files(out, names.iter().map(String::as_str), frame);
        if !frames.force && crate::frames::complete(&files) {
            eprintln!("frame {frame}: complete, skipped");
            summary.skipped.push(frame);
            continue;
        }
        let rendered = crate::frames::frame_time(frame, frames.fps).and_then(|t| render(t, &|file| frames.names.file(file, frame)));
        match rendered {
            Ok(ms) => {
                eprintln!("frame {frame}: rendered in {ms:.1} ms");
                summary.rendered.push(frame);
            }
            Err(e) => {
                eprintln!("frame {frame}: failed: {}", for_stderr(&e));
                summary.failed.push((frame, e));
            }
        }
    }
    let line = format!("frames {}..{}: {}", frames.range.first, frames.range.last, summary.line());
    eprintln!("{line}");
    // The worst failure sets the exit code: 1 where the user's input is at fault, else 2.
    match summary.failed.iter().map(|(_, e)| e.exit_code()).max() {
        None => Ok(()),
        Some(1) => Err(MirageError::User(line)),
        Some(_) => Err(MirageError::Environment(line)),
    }
}

fn bench(registry: &Registry, graph: &Path, runs: usize, choices: &[BackendChoice], steps: bool, unfused: bool, limits: &Limits) -> Result<(), MirageError> {
    let mut loaded = load_graph(graph, &registry, &[], limits)?;
    if unfused {
        loaded.plan = Arc::new(loaded.plan.unfused());
    }
    let choices = if choices.is_empty() { vec![BackendChoice::Cpu, BackendChoice::Gpu] } else { choices.to_vec() };
    let (w, h) = loaded.plan.size;
    println!("{}: {}×{}, {} steps, {} runs each", graph.display(), w, h, loaded.plan.steps.len(), runs.max(1));
    let mut medians = Vec::new();
    for choice in choices {
        let (backend, note) = Backend::select(choice, registry)?;
        if let Some(note) = note {
            eprintln!("note: {note}");
        }
        let mut execution = backend.prepare(loaded.plan.clone())?;
        // The steady state: every run overwrites the outputs of the warm-up run.
        let mut outputs = Vec::new();
        execution.run_into(&Default::default(), |_, _| {}, &mut outputs)?;
        let mut times: Vec<f64> = (0..runs.max(1))
            .map(|_| {
                let t = Instant::now();
                execution.run_into(&Default::default(), |_, _| {}, &mut outputs).map(|()| t.elapsed().as_secs_f64() * 1e3)
            })
            .collect::<Result<_, _>>()?;
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!("{:<40} median {median:>9.3} ms  min {:>9.3} ms  {:>8.1} Mpix/s", backend.description(), times[0], (w as f64 * h as f64) / (median * 1e3));
        medians.push((backend.name(), median));
        if steps {
            let timed: Vec<Vec<mirage_graph::StepTime>> = (0..runs.max(1)).map(|_| execution.run_timed(&Default::default()).map(|(_, t)| t)).collect::<Result<_, _>>()?;
            let image_bytes = w as u64 * h as u64 * 16;
            let memcpy = crate::steps::memcpy_seconds((w, h), 5);
            println!("  per step ({}), median of {} runs:", execution.timing_method(), runs.max(1));
            println!("{}", crate::steps::report(execution.plan(), &timed, memcpy, image_bytes));
        }
    }
    if let [(a, ta), (b, tb)] = medians[..] {
        println!("{a}/{b} time ratio {:.2}", ta / tb);
    }
    Ok(())
}

fn chart_command(registry: &Registry, chart: ChartKind, out: Option<PathBuf>) -> Result<(), MirageError> {
    let path = out.unwrap_or_else(|| PathBuf::from(format!("{}.svg", chart_name(chart))));
    draw_chart(registry, chart, &path)?;
    println!("wrote {} chart to {}", chart_name(chart), path.display());
    Ok(())
}

/// `mirage bench --report DIR`: every chart, then the examples of `graphs/` (where the command
/// runs from the repository) rendered on the CPU, then the page (see [`crate::report`]).
fn report(registry: &Registry, dir: &Path, quick: bool, only: &[ChartKind]) -> Result<(), MirageError> {
    use clap::ValueEnum;
    std::fs::create_dir_all(dir).map_err(|e| MirageError::Environment(format!("cannot create {}: {e}", dir.display())))?;
    let mut charts = Vec::new();
    for &kind in ChartKind::value_variants() {
        if (quick && matches!(kind, ChartKind::Envmap)) || !(only.is_empty() || only.contains(&kind)) {
            continue;
        }
        eprintln!("chart {}", chart_name(kind));
        charts.push(draw_chart(registry, kind, &dir.join(format!("{}.svg", chart_name(kind))))?);
    }
    let cpu = Backend::cpu(registry, None)?;
    let mut machine = format!("CPU backend: {}", cpu.description());
    if let Ok(gpu) = Backend::gpu(registry) {
        machine.push_str(&format!("; GPU backend: {}", gpu.description()));
    }
    let mut rendered = Vec::new();
    let mut graphs: Vec<PathBuf> = std::fs::read_dir("graphs").map(|d| d.filter_map(Result::ok).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "ron")).collect()).unwrap_or_default();
    graphs.sort();
    for graph in graphs {
        let stem = graph.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let out = dir.join("examples").join(&stem);
        let written = load_graph(&graph, &registry, &[], &Limits::default()).and_then(|loaded| {
            let images = cpu.prepare(loaded.plan.clone())?.render(&mirage_core::SubframeContext::default())?;
            let paths = crate::output::write_outputs(&loaded.plan, &images, &out)?;
            let picture = out.join("plan.svg");
            crate::report::write_file(&picture, &crate::plan_picture::plan_svg(&loaded.graph, &loaded.plan)?)?;
            Ok((paths, picture, loaded.plan))
        });
        match written {
            Ok((paths, picture, plan)) => {
                let images = paths.iter().filter(|p| p.extension().is_some_and(|x| x == "png")).filter_map(|p| p.strip_prefix(dir).ok()).map(|p| p.display().to_string()).collect();
                let m = &plan.memory;
                let fused = plan.fused.iter().map(|p| p.steps.len()).sum();
                let plan_picture = picture.strip_prefix(dir).map(|p| p.display().to_string()).unwrap_or_default();
                rendered.push(crate::report::Rendered { graph: graph.display().to_string(), images, plan_picture, memory: [m.naive_bytes, m.aliased_bytes, m.lower_bound_bytes], steps: (plan.steps.len(), fused) });
            }
            Err(e) => eprintln!("{}: not rendered: {}", graph.display(), e.report()),
        }
    }
    // The peer benchmark's last tables, where the command runs from the repository.
    let peer_file = Path::new("target/peer/peer.md");
    // (Its first line says when and on what it ran.)
    let peer = std::fs::read_to_string(peer_file).ok().map(|text| crate::report::Peer { source: peer_file.display().to_string(), text });
    crate::report::write(dir, &charts, &rendered, peer.as_ref(), &machine)?;
    println!("wrote the report to {}", dir.join("index.html").display());
    Ok(())
}

/// Both backends for a chart: a machine without a GPU adapter charts the CPU alone, and says so.
fn chart_backends(registry: &Registry) -> Result<Vec<Backend>, MirageError> {
    let mut backends = vec![Backend::cpu(registry, None)?];
    match Backend::gpu(registry) {
        Ok(gpu) => backends.push(gpu),
        Err(e) => eprintln!("no GPU adapter ({e}): charting the CPU backend only"),
    }
    Ok(backends)
}

/// Where a stability sweep counts a method as failed: an RMSE of one 8-bit level, in linear light.
const LEVEL: f64 = 1.0 / 255.0;

fn chart_name(chart: ChartKind) -> &'static str {
    match chart {
        ChartKind::Fog => "fog",
        ChartKind::VertexFog => "vertex-fog",
        ChartKind::AccumPatterns => "accum-patterns",
        ChartKind::AccumPrecision => "accum-precision",
        ChartKind::Envmap => "envmap",
        ChartKind::EnvmapParallax => "envmap-parallax",
        ChartKind::SphereTexgen => "sphere-texgen",
        ChartKind::Bump => "bump",
        ChartKind::BumpTime => "bump-time",
        ChartKind::BlendTime => "blend-time",
        ChartKind::OitDepth => "oit-depth",
        ChartKind::Scaling => "scaling",
        ChartKind::AccumTime => "accum-time",
        ChartKind::Framework => "framework",
        ChartKind::FogTime => "fog-time",
    }
}

/// Draws `chart` into the SVG file `path` (and any pictures beside it), printing its table;
/// what it drew, for the report.
fn draw_chart(registry: &Registry, chart: ChartKind, path: &Path) -> Result<crate::report::Drawn, MirageError> {
    use crate::chart::{Legend, Series, accumulation_patterns, accumulation_precision, fog_functions, line_chart, vertex_fog_error};
    let name = chart_name(chart);
    let mut drawn = crate::report::Drawn { name, title: String::new(), x_label: String::new(), y_label: String::new(), series: Vec::new(), pictures: Vec::new(), note: crate::chart_notes::note(name) };
    let mut line_chart = |path: &Path, title: &str, x_label: &str, y_label: &str, series: &[Series], log: bool, legend: Legend| -> Result<(), MirageError> {
        line_chart(path, title, x_label, y_label, series, log, legend)?;
        (drawn.title, drawn.x_label, drawn.y_label, drawn.series) = (title.into(), x_label.into(), y_label.into(), series.to_vec());
        Ok(())
    };
    let mut written = Vec::new();
    let table = |series: &[Series], unit: &str| {
        for s in series {
            let row: Vec<String> = s.points.iter().map(|(x, e)| if x.to_string().len() <= 8 { format!("{x} {unit}: {e:.2e}") } else { format!("{x:.2} {unit}: {e:.2e}") }).collect();
            println!("{:<12} {}", s.name, row.join(", "));
        }
    };
    match chart {
        ChartKind::Fog => line_chart(path, "Fog factor f against distance", "distance d", "f (1: no fog)", &fog_functions(60.0), false, Legend::UpperRight)?,
        ChartKind::VertexFog => {
            let series = crate::chart::with_failure_marks(crate::chart::toward_coarse(vertex_fog_error(registry)?), LEVEL, "RMSE past one 8-bit level");
            table(&series, "tris");
            line_chart(path, "Per-vertex against per-pixel fog (RMSE)", "floor triangles", "RMSE, linear light", &series, true, Legend::UpperRight)?
        }
        ChartKind::AccumPatterns => {
            let series = accumulation_patterns(registry)?;
            table(&series, "subframes");
            line_chart(path, "Edge anti-aliasing against the exact pixel coverage", "samples per pixel N (subframes; MSAA: 4)", "RMS error on edge pixels, 8-bit levels", &series, true, Legend::LowerLeft)?
        }
        ChartKind::AccumPrecision => {
            let backends = chart_backends(registry)?;
            let series = crate::chart::with_failure_marks(accumulation_precision(registry, &backends)?, LEVEL, "RMSE past one 8-bit level");
            table(&series, "subframes");
            line_chart(path, "Accumulation buffer against f64, same subframes", "subframes N", "RMSE, linear light", &series, true, Legend::LowerRight)?
        }
        ChartKind::Envmap => {
            let backends = chart_backends(registry)?;
            let (series, points) = crate::chart::envmap_error_time(registry, &backends)?;
            let series = crate::chart::with_pareto_front(series);
            println!("| layout | resolution | backend | frame ms | RMSE |");
            println!("|---|---|---|---|---|");
            for p in &points {
                println!("| {} | {} | {} | {:.1} | {:.4} |", p.layout, p.resolution, p.backend, p.ms, p.rmse);
            }
            line_chart(path, "Mirror ball: reflection error against frame time (256², sky)", "frame time, ms", "RMSE, linear light", &series, true, Legend::UpperRight)?
        }
        ChartKind::SphereTexgen => {
            let series = crate::chart::with_failure_marks(crate::chart::toward_coarse(crate::chart::sphere_texgen_error(registry)?), LEVEL, "RMSE past one 8-bit level");
            table(&series, "tris");
            line_chart(path, "Per-vertex against per-pixel sphere mapping (RMSE)", "ball triangles", "RMSE, linear light", &series, true, Legend::UpperRight)?
        }
        ChartKind::Bump => {
            // Listed from high bumps to low: failure lies toward the higher ones.
            let series = crate::chart::with_failure_marks(crate::chart::toward_coarse(crate::chart::bump_error_height(registry)?), 0.01, "RMS angle past 0.01 rad");
            table(&series, "high");
            line_chart(path, "Bumped ball: normal error against the height of the bumps", "bump height (ball radius 1)", "RMS angle to the exact normal, rad", &series, true, Legend::UpperLeft)?
        }
        ChartKind::BumpTime => {
            let backends = chart_backends(registry)?;
            // The maps are baked beside the chart.
            let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
            let (series, points) = crate::chart::bump_error_time(registry, &backends, dir)?;
            let series = crate::chart::with_pareto_front(series);
            println!("| technique | backend | frame ms | RMS angle, rad |");
            println!("|---|---|---|---|");
            for p in &points {
                println!("| {} | {} | {:.1} | {:.2e} |", p.technique, p.backend, p.ms, p.error);
            }
            line_chart(path, "Bumped ball, bumps 0.04 high: normal error against frame time", "frame time, ms", "RMS angle to the exact normal, rad", &series, true, Legend::UpperRight)?
        }
        ChartKind::BlendTime => {
            let backends = chart_backends(registry)?;
            let (series, points) = crate::chart::blend_error_time(registry, &backends)?;
            let series = crate::chart::with_pareto_front(series);
            println!("| method | backend | frame ms | RMSE |");
            println!("|---|---|---|---|");
            for p in &points {
                println!("| {} | {} | {:.1} | {:.2e} |", p.method, p.backend, p.ms, p.rmse);
            }
            line_chart(path, "Translucent tangle: error against the exact sort, against frame time", "frame time, ms", "RMSE against the per-pixel sorted reference", &series, true, Legend::UpperRight)?
        }
        ChartKind::OitDepth => {
            let series = crate::chart::with_failure_marks(crate::chart::oit_depth(registry)?, LEVEL, "RMSE past one 8-bit level");
            table(&series, "deep");
            line_chart(path, "Stacked panes (opacity 0.4): error against the exact sort by depth complexity", "panes one behind another", "RMSE against the per-pixel sorted reference", &series, true, Legend::LowerRight)?
        }
        ChartKind::AccumTime => {
            let backends = chart_backends(registry)?;
            let series = crate::chart::accum_error_time(registry, &backends)?;
            table(&series, "ms");
            line_chart(path, "Edge anti-aliasing: error against the exact coverage, against frame time (128 × 96)", "frame time, ms", "RMS error on edge pixels, 8-bit levels", &series, true, Legend::UpperRight)?
        }
        ChartKind::Scaling => {
            let backends = chart_backends(registry)?;
            let (by_size, by_subframes) = crate::chart::scaling(registry, &backends)?;
            let mut series: Vec<Series> = by_size.into_iter().map(|s| Series { name: format!("{}: 128² … 2048², 1 subframe", s.name), points: s.points }).collect();
            series.extend(by_subframes.into_iter().map(|s| Series { name: format!("{}: 256², 1 … 256 subframes", s.name), points: s.points.iter().map(|&(n, ms)| (n * 65536.0, ms)).collect() }));
            table(&series, "px·subframes");
            line_chart(path, "Frame time against work: resolution and subframes (lit ball, fog, accumulation)", "pixels × subframes", "median frame time, ms", &series, true, Legend::UpperLeft)?
        }
        ChartKind::FogTime => {
            let backends = chart_backends(registry)?;
            let (series, per_pixel) = crate::chart::fog_error_time(registry, &backends)?;
            table(&series, "ms");
            let per_pixel: Vec<String> = per_pixel.iter().map(|(b, ms)| format!("{b} {ms:.1} ms")).collect();
            println!("per-pixel fog, the reference: {}", per_pixel.join(", "));
            let title = format!("Per-vertex fog: error against frame time (per-pixel fog: {})", per_pixel.join(", "));
            line_chart(path, &title, "frame time, ms", "RMSE against per-pixel fog, linear light", &series, true, Legend::UpperRight)?
        }
        ChartKind::Framework => {
            let backends = chart_backends(registry)?;
            let series = crate::chart::framework_costs(registry, &backends)?;
            table(&series, "nodes");
            for s in &series {
                println!("{:<32} {:.4} ms per node", s.name, crate::chart::slope(&s.points));
            }
            line_chart(path, "The framework's own cost against the node count (a chain of Mix nodes at 16²)", "nodes", "median time, ms", &series, true, Legend::UpperLeft)?
        }
        ChartKind::EnvmapParallax => {
            let (series, pictures) = crate::chart::envmap_parallax(registry)?;
            // The map fails where parallax doubles its own error (the flat series).
            let own = series.get(1).and_then(|s| s.points.first()).map_or(f64::INFINITY, |p| p.1);
            let series = crate::chart::with_failure_marks(series, 2.0 * own, "error twice the map's own");
            table(&series, "apart");
            line_chart(path, "Mirror ball beside another ball: environment map against ray tracing", "distance between the centres", "RMSE, linear light", &series, true, Legend::UpperRight)?;
            // The closest distance as pictures, beside the chart.
            for (picture, what) in pictures.iter().zip(["mapped", "traced"]) {
                let file = path.with_file_name(format!("{}-{what}.png", path.file_stem().and_then(|s| s.to_str()).unwrap_or(name)));
                let (linear, premultiplied) = (mirage_core::color::Transfer::Linear, mirage_core::color::Alpha::Premultiplied);
                mirage_core::io::write_image(&file, picture, mirage_core::io::FileFormat::Png8, linear, premultiplied).map_err(|e| MirageError::Environment(e.to_string()))?;
                println!("wrote {}", file.display());
                written.push(file);
            }
        }
    }
    drawn.pictures = written;
    Ok(drawn)
}

fn compare(a: &Path, b: &Path, json: bool) -> Result<(), MirageError> {
    let load = |p: &Path| mirage_core::io::load_image(p).map_err(|e| MirageError::User(e.to_string()));
    let (ia, ib) = (load(a)?, load(b)?);
    let m = mirage_core::metrics::compare(&ia, &ib).ok_or_else(|| {
        MirageError::User(format!("images differ in size: {}×{} and {}×{}", ia.width(), ia.height(), ib.width(), ib.height()))
    })?;
    let flip = crate::flip::flip_mean(&ia, &ib).unwrap_or(f64::NAN);
    if json {
        let value = serde_json::json!({
            "rmse": m.rmse, "max_abs": m.max_abs,
            // Identical images have an infinite PSNR, which JSON has no number for: null, and
            // `identical` says so.
            "psnr": m.psnr.is_finite().then_some(m.psnr),
            "identical": m.max_abs == 0.0 && m.non_finite == 0,
            "non_finite": m.non_finite,
            "flip_mean": flip,
        });
        println!("{value}");
    } else {
        println!("RMSE {:.6e}\nmax abs {:.6e}\nPSNR {:.2} dB\nnon-finite pixels {}\nFLIP mean {flip:.6}", m.rmse, m.max_abs, m.psnr, m.non_finite);
    }
    Ok(())
}

fn test(registry: Registry, paths: Vec<PathBuf>, bless: bool) -> Result<(), MirageError> {
    let paths = if paths.is_empty() { vec![PathBuf::from("tests/graphs"), PathBuf::from("graphs")] } else { paths };
    let files: Vec<PathBuf> = paths.iter().filter(|p| p.exists()).flat_map(|p| collect_test_files(p)).collect();
    if let Some(missing) = paths.iter().find(|p| !p.exists()) {
        return Err(MirageError::User(format!("no such test path `{}`", missing.display())));
    }
    let mut backends = Backends::new(registry);
    let (mut passed, mut failed) = (0, 0);
    for file in &files {
        let outcome = run_test_file(file, &mut backends, bless);
        for note in &outcome.notes {
            println!("  note: {note}");
        }
        if outcome.passed() {
            passed += 1;
            println!("ok     {}", outcome.name);
        } else {
            failed += 1;
            println!("FAILED {}", outcome.name);
            for f in &outcome.failures {
                for line in f.lines() {
                    println!("    {line}");
                }
            }
        }
    }
    println!("{passed} passed, {failed} failed");
    match backends.gpu_failure() {
        // The machine's fault, not the graphs': exit 2.
        Some(why) if failed > 0 => Err(MirageError::Environment(format!("{failed} graph test(s) failed; the GPU backend could not be opened: {why}"))),
        _ if failed > 0 => Err(MirageError::User(format!("{failed} graph test(s) failed"))),
        _ => Ok(()),
    }
}
