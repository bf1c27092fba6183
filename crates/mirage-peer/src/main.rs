//! The peer benchmark (`cargo xtask peer`): the classic scenes rendered by fixed-function OpenGL
//! through OSMesa (Mesa's llvmpipe), by mirage on its CPU and GPU backends, and by a minimal
//! hand-written wgpu program (the GPU backend's own baseline), all in one run; one table of
//! median times and ratios, and one of image differences.
//!
//! ```text
//! mirage-peer --gl PEER_GL [--runs N] [--size WxH] [--out DIR] [--scene NAME]...
//! ```
//!
//! PEER_GL is gl/peer_gl.c compiled (the xtask builds it). Every implementation is timed over one
//! complete frame: render, and the pixels in host memory (8-bit for OpenGL and the baseline, f32
//! for mirage, as `execution.run` returns them). One warm-up frame, then the median of N.

mod baseline;
mod compare;
mod mirage_run;
mod scenes;

use std::fmt::Write as _;
use compare::{Difference, difference, difference_image, linear_rgba8, write_png};
use mirage::Registry;
use mirage::backend::BackendChoice;
use scenes::{SCENES, Scene};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

const USAGE: &str = "usage: mirage-peer --gl PEER_GL [--runs N] [--size WxH] [--out DIR] [--scene NAME]...";
const MAX_SIDE: u32 = 16384;
const MAX_RUNS: usize = 1000;

struct Args {
    gl: PathBuf,
    runs: usize,
    size: (u32, u32),
    out: PathBuf,
    scenes: Vec<&'static Scene>,
}

fn main() -> ExitCode {
    match parse_args(std::env::args().skip(1).collect()).and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("mirage-peer: {e}");
            ExitCode::FAILURE
        }
    }
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(|| format!("--size `{s}`: expected WIDTHxHEIGHT, e.g. 1920x1080"))?;
    let side = |v: &str| match v.trim().parse::<u32>() {
        Ok(n) if (1..=MAX_SIDE).contains(&n) => Ok(n),
        _ => Err(format!("--size `{s}`: width and height must be whole numbers from 1 to {MAX_SIDE}")),
    };
    Ok((side(w)?, side(h)?))
}

fn parse_args(args: Vec<String>) -> Result<Args, String> {
    let (mut gl, mut runs, mut size, mut out, mut names) = (None, 7, (1920, 1080), PathBuf::from("target/peer"), Vec::new());
    let mut it = args.into_iter();
    while let Some(a) = it.next() {
        let mut value = |flag: &str| it.next().ok_or_else(|| format!("{flag} needs a value\n{USAGE}"));
        match a.as_str() {
            "--gl" => gl = Some(PathBuf::from(value("--gl")?)),
            "--runs" => {
                let v = value("--runs")?;
                runs = match v.parse::<usize>() {
                    Ok(n) if (1..=MAX_RUNS).contains(&n) => n,
                    _ => return Err(format!("--runs `{v}`: expected a whole number from 1 to {MAX_RUNS}")),
                };
            }
            "--size" => size = parse_size(&value("--size")?)?,
            "--out" => out = PathBuf::from(value("--out")?),
            "--scene" => names.push(value("--scene")?),
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument `{other}`\n{USAGE}")),
        }
    }
    let gl = gl.ok_or_else(|| format!("--gl PEER_GL is needed (`cargo xtask peer` builds it from crates/mirage-peer/gl/peer_gl.c)\n{USAGE}"))?;
    let scenes = if names.is_empty() {
        SCENES.iter().collect()
    } else {
        names
            .iter()
            .map(|n| {
                SCENES.iter().find(|s| s.name == n).ok_or_else(|| {
                    let known: Vec<&str> = SCENES.iter().map(|s| s.name).collect();
                    format!("--scene `{n}`: no such scene (known: {})", known.join(", "))
                })
            })
            .collect::<Result<_, _>>()?
    };
    Ok(Args { gl, runs, size, out, scenes })
}

/// The median of a non-empty list.
fn median(times: &[f64]) -> f64 {
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    let n = t.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        t[n / 2]
    } else {
        0.5 * (t[n / 2 - 1] + t[n / 2])
    }
}

fn summary(times: &[f64]) -> String {
    let list: Vec<String> = times.iter().map(|t| format!("{t:.1}")).collect();
    format!("median {:.2} ms (runs: {})", median(times), list.join(" "))
}

/// The workspace root: graphs are named relative to it.
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// What OpenGL measured for one scene.
struct GlRun {
    times: Vec<f64>,
    renderer: String,
    version: String,
    pixels: Vec<u8>,
}

/// Runs peer_gl for `scene` and reads back its timings and image. llvmpipe's thread count is
/// LP_NUM_THREADS, passed on from this process's environment (2 where it is unset).
fn run_gl(gl: &Path, scene: &Scene, size: (u32, u32), runs: usize, out: &Path) -> Result<GlRun, String> {
    let raw = out.join(format!("{}_gl.rgba", scene.name));
    let texture = scene.texture.map(|file| write_texture(&root().join(file), &out.join(format!("{}_texture.rgb", scene.name)))).transpose()?;
    let threads = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "2".into());
    let output = Command::new(gl)
        .args([scene.name.to_string(), size.0.to_string(), size.1.to_string(), runs.to_string()])
        .arg(&raw)
        .args(texture.as_ref())
        .env("LP_NUM_THREADS", threads)
        .output()
        .map_err(|e| format!("cannot run the OpenGL program `{}`: {e} (`cargo xtask peer` builds it)", gl.display()))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    if !output.status.success() {
        return Err(format!("the OpenGL program failed on {} ({}): {}", scene.name, output.status, String::from_utf8_lossy(&output.stderr).trim()));
    }
    let (mut times, mut renderer, mut version) = (Vec::new(), String::new(), String::new());
    for line in stdout.lines() {
        if let Some(t) = line.strip_prefix("time_ms ") {
            times.push(t.trim().parse::<f64>().map_err(|_| format!("the OpenGL program printed a bad time: `{line}`"))?);
        } else if let Some(r) = line.strip_prefix("renderer ") {
            renderer = r.to_string();
        } else if let Some(v) = line.strip_prefix("version ") {
            version = v.to_string();
        }
    }
    if times.len() != runs {
        return Err(format!("the OpenGL program printed {} times for {runs} runs", times.len()));
    }
    let pixels = std::fs::read(&raw).map_err(|e| format!("cannot read {}: {e}", raw.display()))?;
    if pixels.len() != size.0 as usize * size.1 as usize * 4 {
        return Err(format!("{} holds {} bytes, not {}×{} RGBA8", raw.display(), pixels.len(), size.0, size.1));
    }
    Ok(GlRun { times, renderer, version, pixels })
}

/// The image file `file` as the OpenGL program takes a texture: RGB, 8 bits, row 0 at the top,
/// each channel round(v·255) of the linear values mirage decodes (so that an 8-bit texture of
/// mirage's, from the same file, holds the same bytes), written to `raw`.
fn write_texture(file: &Path, raw: &Path) -> Result<PathBuf, String> {
    let image = mirage::core::io::load_image(file).map_err(|e| format!("cannot read the texture {}: {e}", file.display()))?;
    let bytes: Vec<u8> = linear_rgba8(&image).chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    std::fs::write(raw, bytes).map_err(|e| format!("cannot write {}: {e}", raw.display()))?;
    Ok(raw.to_path_buf())
}

/// The baseline's timed frames and last image.
fn run_baseline(gpu: &baseline::Gpu, build: baseline::Build, size: (u32, u32), runs: usize) -> Result<(Vec<f64>, Vec<u8>), String> {
    let mut program = build(gpu, size)?;
    let mut pixels = Vec::new();
    program.frame(gpu, &mut pixels)?;
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        program.frame(gpu, &mut pixels)?;
        times.push(t.elapsed().as_secs_f64() * 1e3);
    }
    Ok((times, pixels))
}

struct Row {
    title: &'static str,
    gl: f64,
    cpu: f64,
    gpu: f64,
    /// None for a scene without a hand-written wgpu program.
    baseline: Option<f64>,
    gl_cpu: Difference,
    gl_gpu: Difference,
    baseline_gpu: Option<Difference>,
    gl_baseline: Option<Difference>,
}

/// Today's date (UTC), from the system clock: days since 1970 to a civil date.
fn today() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    // Howard Hinnant's civil_from_days.
    let z = secs.div_euclid(86_400) + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + (month <= 2) as i64;
    format!("{year:04}-{month:02}-{day:02}")
}

fn run(args: Args) -> Result<(), String> {
    let Args { gl, runs, size, out, scenes } = args;
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let registry = Registry::with_builtins();
    let cpu = mirage_run::backend(&registry, BackendChoice::Cpu)?;
    let gpu = mirage_run::backend(&registry, BackendChoice::Gpu)?;
    let device = baseline::Gpu::new()?;
    let (mut rows, mut gl_name, mut descriptions) = (Vec::new(), String::new(), (String::new(), String::new()));
    for scene in scenes {
        eprintln!("{}: {}×{}, one warm-up then {runs} runs each", scene.name, size.0, size.1);
        let plan = mirage_run::load(&registry, &root().join(scene.graph), size)?;

        let g = run_gl(&gl, scene, size, runs, &out)?;
        eprintln!("  OpenGL ({}):       {}", g.renderer, summary(&g.times));
        gl_name = format!("{}, {}", g.renderer, g.version);
        let baseline = scene.baseline.map(|build| run_baseline(&device, build, size, runs)).transpose()?;
        if let Some((times, _)) = &baseline {
            eprintln!("  wgpu baseline ({}): {}", device.adapter, summary(times));
        }
        let c = mirage_run::measure(&cpu, &plan, runs)?;
        eprintln!("  mirage {}:  {}", c.backend, summary(&c.times));
        let m = mirage_run::measure(&gpu, &plan, runs)?;
        eprintln!("  mirage {}:  {}", m.backend, summary(&m.times));
        descriptions = (c.backend.clone(), m.backend.clone());

        let (cpu_pixels, gpu_pixels) = (linear_rgba8(&c.image), linear_rgba8(&m.image));
        let differ = |a: &[u8], b: &[u8], what: &str| difference(a, b).ok_or_else(|| format!("{}: {what} images differ in size", scene.name));
        let row = Row {
            title: scene.title,
            gl: median(&g.times),
            cpu: median(&c.times),
            gpu: median(&m.times),
            baseline: baseline.as_ref().map(|(times, _)| median(times)),
            gl_cpu: differ(&g.pixels, &cpu_pixels, "OpenGL and mirage CPU")?,
            gl_gpu: differ(&g.pixels, &gpu_pixels, "OpenGL and mirage GPU")?,
            baseline_gpu: baseline.as_ref().map(|(_, pixels)| differ(pixels, &gpu_pixels, "baseline and mirage GPU")).transpose()?,
            gl_baseline: baseline.as_ref().map(|(_, pixels)| differ(&g.pixels, pixels, "OpenGL and baseline")).transpose()?,
        };
        let png = |what: &str, pixels: &[u8]| write_png(&out.join(format!("{}_{what}.png", scene.name)), pixels, size);
        png("gl", &g.pixels)?;
        png("mirage_cpu", &cpu_pixels)?;
        if let Some((_, pixels)) = &baseline {
            png("baseline", pixels)?;
            png("diff_baseline_mirage_gpu", &difference_image(pixels, &gpu_pixels, 32))?;
        }
        png("mirage_gpu", &gpu_pixels)?;
        png("diff_gl_mirage_cpu", &difference_image(&g.pixels, &cpu_pixels, 32))?;
        let _ = std::fs::remove_file(out.join(format!("{}_gl.rgba", scene.name)));
        let _ = std::fs::remove_file(out.join(format!("{}_texture.rgb", scene.name)));
        rows.push(row);
    }

    // The tables, printed and kept as peer.md beside the images (the report shows it).
    let mut text = String::new();
    let lavapipe_threads = std::env::var("LP_NUM_THREADS").map_or("unset (all cores)".to_string(), |t| t);
    let _ = writeln!(text, 
        "Peer benchmark, {}, {}×{}, median of {runs} runs after one warm-up. OpenGL: {gl_name}, OSMesa, LP_NUM_THREADS={}; mirage {}; mirage GPU backend and wgpu baseline on {} (LP_NUM_THREADS {lavapipe_threads}).",
        today(),
        size.0,
        size.1,
        std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "2".into()),
        descriptions.0,
        device.adapter,
    );
    text.push('\n');
    let _ = writeln!(text, "| scene | OpenGL | mirage CPU | mirage GPU | wgpu baseline | mirage CPU / OpenGL | mirage GPU / OpenGL | mirage GPU / baseline |");
    let _ = writeln!(text, "|---|---|---|---|---|---|---|---|");
    // A scene without a hand-written wgpu program has no baseline column.
    let or_dash = |v: Option<String>| v.unwrap_or_else(|| "—".into());
    for r in &rows {
        let _ = writeln!(text, 
            "| {} | {:.1} ms | {:.1} ms | {:.1} ms | {} | {:.2}× | {:.2}× | {} |",
            r.title,
            r.gl,
            r.cpu,
            r.gpu,
            or_dash(r.baseline.map(|b| format!("{b:.1} ms"))),
            r.cpu / r.gl,
            r.gpu / r.gl,
            or_dash(r.baseline.map(|b| format!("{:.2}×", r.gpu / b)))
        );
    }
    text.push('\n');
    let _ = writeln!(text, "Image differences in linear 8-bit levels (R, G, B; mirage's f32 output as round(v·255)):");
    text.push('\n');
    let _ = writeln!(text, "| scene | OpenGL vs mirage CPU | OpenGL vs mirage GPU | wgpu baseline vs mirage GPU | OpenGL vs wgpu baseline |");
    let _ = writeln!(text, "|---|---|---|---|---|");
    for r in &rows {
        let or_dash = |d: Option<Difference>| d.map_or_else(|| "—".into(), |d| d.to_string());
        let _ = writeln!(text, "| {} | {} | {} | {} | {} |", r.title, r.gl_cpu, r.gl_gpu, or_dash(r.baseline_gpu), or_dash(r.gl_baseline));
    }
    text.push('\n');
    let _ = writeln!(text, "Images (linear 8-bit values, not sRGB-encoded) and differences (×32) in {}.", out.display());
    print!("{text}");
    std::fs::write(out.join("peer.md"), &text).map_err(|e| format!("cannot write {}: {e}", out.join("peer.md").display()))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(a: &[&str]) -> Result<Args, String> {
        parse_args(a.iter().map(|s| s.to_string()).collect())
    }

    #[test]
    fn arguments_and_their_errors() {
        let a = args(&["--gl", "x", "--runs", "3", "--size", "640x360", "--scene", "fog_floor"]).unwrap();
        assert_eq!((a.runs, a.size, a.scenes.len()), (3, (640, 360), 1));
        let d = args(&["--gl", "x"]).unwrap();
        assert_eq!((d.runs, d.size, d.scenes.len()), (7, (1920, 1080), SCENES.len()));
        assert_eq!(parse_size("1920×1080"), Ok((1920, 1080)));
        for bad in [
            &["--runs", "0"][..],
            &["--runs", "x"],
            &["--size", "0x10"],
            &["--size", "10"],
            &["--size", "99999x1"],
            &["--scene", "frog"],
            &["--bogus"],
            &["--runs"],
        ] {
            let mut v = vec!["--gl", "x"];
            v.extend_from_slice(bad);
            assert!(args(&v).is_err(), "{bad:?}");
        }
        assert!(args(&[]).err().is_some_and(|e| e.contains("--gl")));
    }

    #[test]
    fn medians() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert_eq!(median(&[5.0]), 5.0);
    }

    #[test]
    fn date_is_a_civil_date() {
        let d = today();
        assert_eq!(d.len(), 10);
        assert!(d.starts_with("20"), "{d}");
    }
}
