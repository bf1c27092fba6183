//! `cargo xtask test`: make sure a Vulkan driver exists (Mesa's lavapipe where there is no
//! GPU), then run the whole test suite. The GPU backend is tested on every run: a machine with
//! no Vulkan driver gets one installed, and a missing adapter fails the tests. Headless
//! Chromium, for the report's browser test, is installed where it is missing too, and so are
//! the render-farm tools (openjd-cli, kubernetes-validate) in `target/farm-tools`.
//!
//! `cargo xtask mutants`: mutation testing with cargo-mutants (not part of `test`; see the
//! README's "Mutation testing").
//!
//! `cargo xtask peer [--runs N] [--size WxH] [--scene NAME]...`: the peer benchmark, fixed-function
//! OpenGL through OSMesa beside mirage (not part of `test`; see the README's "Peer benchmark").
//!
//! `cargo xtask report DIR [--quick]`: every chart and the report in one command: the peer
//! benchmark (3 runs with `--quick`, else 7), then `mirage bench --report DIR`, which shows it.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("test") => report(ensure_vulkan_driver().and_then(|()| ensure_chromium()).and_then(|()| ensure_openexr_tools()).and_then(|()| ensure_farm_tools()).and_then(|()| cargo_test(&args[1..])).and_then(|()| cargo_doc())),
        Some("bench") => report(ensure_vulkan_driver().and_then(|()| cargo_bench()).and_then(|()| bench_table())),
        Some("bench-table") => report(bench_table()),
        Some("mutants") if args.get(1).is_some_and(|a| a == "--constants") => report(constant_mutants(&args[2..])),
        Some("mutants") => report(mutants(&args[1..])),
        Some("fuzz") => report(fuzz(&args[1..])),
        Some("peer") => report(ensure_vulkan_driver().and_then(|()| ensure_osmesa()).and_then(|()| peer(&args[1..]))),
        Some("report") => report(ensure_vulkan_driver().and_then(|()| ensure_osmesa()).and_then(|()| full_report(&args[1..]))),
        _ => {
            eprintln!("usage: cargo xtask test [-- extra cargo test arguments] | bench | bench-table | mutants [-p PACKAGE]... [-f FILE]... [cargo-mutants arguments] | mutants --constants -p PACKAGE FILE... [-- cargo test arguments] | fuzz [--runs N] [--seed S] [--findings DIR] | peer [--runs N] [--size WxH] [--scene NAME]... | report DIR [--quick]");
            ExitCode::from(2)
        }
    }
}

fn report(r: Result<(), String>) -> ExitCode {
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

const ICD_DIRS: &[&str] = &["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d", "/usr/local/share/vulkan/icd.d"];

fn has_vulkan_driver() -> bool {
    let loader = ["/usr/lib/x86_64-linux-gnu/libvulkan.so.1", "/usr/lib/aarch64-linux-gnu/libvulkan.so.1", "/usr/lib/libvulkan.so.1", "/usr/lib64/libvulkan.so.1"]
        .iter()
        .any(|p| Path::new(p).exists());
    let icd = ICD_DIRS.iter().any(|d| std::fs::read_dir(d).is_ok_and(|mut e| e.next().is_some()));
    loader && icd
}

fn ensure_vulkan_driver() -> Result<(), String> {
    if has_vulkan_driver() {
        return Ok(());
    }
    eprintln!("xtask: no Vulkan driver found; installing Mesa's lavapipe (mesa-vulkan-drivers)");
    let apt = |args: &[&str]| {
        Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .map_err(|e| format!("cannot run apt-get ({e}); install a Vulkan driver (Debian: mesa-vulkan-drivers) by hand"))
    };
    apt(&["update", "-qq"])?;
    let status = apt(&["install", "-y", "-qq", "mesa-vulkan-drivers", "libvulkan1"])?;
    if !status.success() || !has_vulkan_driver() {
        return Err("installing mesa-vulkan-drivers failed: the GPU backend cannot be tested without a Vulkan driver".into());
    }
    Ok(())
}

/// Headless Chromium (Debian: chromium), which the report's browser test loads it in, installed
/// where it is missing.
fn ensure_chromium() -> Result<(), String> {
    ensure_debian_tool("chromium", "chromium", "the report's browser test")
}

/// The OpenEXR tools (Debian: openexr), with whose `exrheader` a test reads mirage's EXR files.
fn ensure_openexr_tools() -> Result<(), String> {
    ensure_debian_tool("exrheader", "openexr", "the EXR tests")
}

/// `tool` on the PATH, installed from the Debian `package` where it is missing.
fn ensure_debian_tool(tool: &str, package: &str, needed_by: &str) -> Result<(), String> {
    // Any answer from the tool will do (exrheader with no file exits non-zero): it ran.
    let found = || Command::new(tool).arg("--version").output().is_ok();
    if found() {
        return Ok(());
    }
    eprintln!("xtask: no {tool} found; installing {package} for {needed_by}");
    for args in [&["update", "-qq"][..], &["install", "-y", "-qq", package]] {
        Command::new("apt-get").args(args).env("DEBIAN_FRONTEND", "noninteractive").status().map_err(|e| format!("cannot run apt-get ({e}); install {package} by hand"))?;
    }
    if found() { Ok(()) } else { Err(format!("installing {package} failed: {needed_by} need {tool}")) }
}

/// Where the render-farm tools live: a Python virtual environment with the Open Job Description
/// CLI (`openjd`) and `kubernetes-validate` (offline Kubernetes schemas), which the farm tests run.
const FARM_TOOLS: &str = "target/farm-tools";

/// The farm tools' virtual environment, made and filled where it is missing (PyPI).
fn ensure_farm_tools() -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let venv = root.join(FARM_TOOLS);
    let tools = ["openjd", "kubernetes-validate"].map(|t| venv.join("bin").join(t));
    if tools.iter().all(|t| t.exists()) {
        return Ok(());
    }
    eprintln!("xtask: installing the render-farm tools (openjd-cli, kubernetes-validate) into {}", venv.display());
    let status = Command::new("python3").arg("-m").arg("venv").arg(&venv).status().map_err(|e| format!("cannot run python3 ({e}): the farm tests need it"))?;
    if !status.success() {
        return Err(format!("python3 -m venv {} failed ({status})", venv.display()));
    }
    let status = Command::new(venv.join("bin/pip"))
        .args(["install", "-q", "--disable-pip-version-check", "openjd-cli", "kubernetes-validate", "pyyaml"])
        .status()
        .map_err(|e| format!("cannot run pip: {e}"))?;
    if status.success() && tools.iter().all(|t| t.exists()) { Ok(()) } else { Err("installing openjd-cli and kubernetes-validate failed: the farm tests need them".into()) }
}

/// OSMesa's headers and library (Debian: libosmesa6-dev), installed where they are missing.
fn ensure_osmesa() -> Result<(), String> {
    let header = Path::new("/usr/include/GL/osmesa.h");
    if header.exists() {
        return Ok(());
    }
    eprintln!("xtask: no OSMesa found; installing Mesa's off-screen OpenGL (libosmesa6-dev)");
    for args in [&["update", "-qq"][..], &["install", "-y", "-qq", "libosmesa6-dev"]] {
        Command::new("apt-get")
            .args(args)
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .map_err(|e| format!("cannot run apt-get ({e}); install OSMesa (Debian: libosmesa6-dev) by hand"))?;
    }
    if header.exists() { Ok(()) } else { Err("installing libosmesa6-dev failed: the peer benchmark needs OSMesa".into()) }
}

/// The peer benchmark: compiles the OpenGL program (crates/mirage-peer/gl/peer_gl.c) with the
/// system C compiler into target/peer/, then runs mirage-peer in release, which runs it beside
/// mirage and the wgpu baseline and prints the table. llvmpipe and lavapipe get
/// LP_NUM_THREADS=2 unless it is set.
fn peer(args: &[String]) -> Result<(), String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let root = root.canonicalize().unwrap_or(root);
    let out = root.join("target/peer");
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let program = out.join("peer_gl");
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args(["-O2", "-Wall", "-o"])
        .arg(&program)
        .arg(root.join("crates/mirage-peer/gl/peer_gl.c"))
        .args(["-lOSMesa", "-lm"])
        .status()
        .map_err(|e| format!("cannot run the C compiler `{cc}`: {e}"))?;
    if !status.success() {
        return Err(format!("compiling crates/mirage-peer/gl/peer_gl.c failed ({status})"));
    }
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let threads = std::env::var("LP_NUM_THREADS").unwrap_or_else(|_| "2".into());
    let status = Command::new(cargo)
        .current_dir(&root)
        .env("LP_NUM_THREADS", threads)
        .args(["run", "--release", "--quiet", "-p", "mirage-peer", "--", "--gl"])
        .arg(&program)
        .arg("--out")
        .arg(&out)
        .args(args)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("the peer benchmark failed ({status})")) }
}

/// The peer benchmark, then the report that shows its tables (`target/peer/peer.md`) beside
/// every chart.
fn full_report(args: &[String]) -> Result<(), String> {
    let quick = args.iter().any(|a| a == "--quick");
    let [dir] = &args.iter().filter(|a| *a != "--quick").collect::<Vec<_>>()[..] else {
        return Err("usage: cargo xtask report DIR [--quick]".into());
    };
    peer(&["--runs".to_string(), if quick { "3" } else { "7" }.to_string()])?;
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let dir = std::path::absolute(dir).map_err(|e| format!("{dir}: {e}"))?;
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut command = Command::new(cargo);
    command.current_dir(&root).args(["run", "--release", "--quiet", "-p", "mirage", "--", "bench", "--report"]).arg(&dir);
    if quick {
        command.arg("--quick");
    }
    let status = command.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("the report failed ({status})")) }
}

/// A folder only this user can enter, under target/, for XDG_RUNTIME_DIR.
fn private_runtime_dir() -> Result<PathBuf, String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../target/xdg-runtime");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).map_err(|e| format!("{}: {e}", dir.display()))?;
    }
    Ok(dir)
}

/// The API documentation, with every warning an error (a broken or private link, say).
fn cargo_doc() -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["doc", "--workspace", "--no-deps", "--quiet"])
        .env("RUSTDOCFLAGS", "-D warnings")
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("the documentation has warnings ({status})")) }
}

fn cargo_test(extra: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let extra: Vec<&str> = extra.iter().map(String::as_str).filter(|a| *a != "--").collect();
    let mut command = Command::new(cargo);
    command.args(["test", "--workspace"]).args(&extra);
    // Tests open lavapipe through the library, which (unlike the command line) cannot set the
    // environment; without XDG_RUNTIME_DIR Mesa's Wayland probe prints an "error" line for each.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        command.env("XDG_RUNTIME_DIR", private_runtime_dir()?);
    }
    let status = command.status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("tests failed ({status})")) }
}

/// The crates mutation testing covers when no `-p` is given.
const MUTANT_PACKAGES: &[&str] = &["mirage-core", "mirage-graph", "mirage-nodes"];

/// `cargo mutants` over the formula and compiler crates, one build at a time.
///
/// `-p/--package NAME` (repeatable; default: mirage-core, mirage-graph, mirage-nodes) and
/// `-f/--file GLOB` (repeatable, e.g. `crates/mirage-core/src/tonemap.rs`) scope the run; any
/// other argument goes to cargo-mutants as it is (`--list`, `--in-diff FILE`, `-o DIR`, `--re`,
/// and `-- ARGS` for `cargo test`). Unless given, `-j 1` and `--timeout 120` are added: each
/// mutant builds in cargo-mutants' own copy of the tree, and a mutant that makes a loop endless
/// counts as caught ("timeout") after 120 s. Equivalent mutants are excluded, each with its
/// reason, in `.cargo/mutants.toml`.
/// The in-process fuzzer (crates/mirage-fuzz) over the tree's graphs, images and OBJ files. The
/// dev profile builds dependencies optimised, so no release build is needed.
fn fuzz(args: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo)
        .args(["run", "--quiet", "-p", "mirage-fuzz", "--"])
        .args(args)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("the fuzzer found inputs that did harm, or failed ({status})")) }
}

fn mutants(args: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let installed = Command::new(&cargo).args(["mutants", "--version"]).output().is_ok_and(|o| o.status.success());
    if !installed {
        return Err("cargo-mutants is not installed: `cargo install cargo-mutants --locked`".into());
    }
    let (mut packages, mut pass) = (Vec::new(), Vec::new());
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-p" | "--package" => packages.push(it.next().ok_or("-p needs a package name")?.clone()),
            "-f" | "--file" => {
                pass.push("--file".to_string());
                pass.push(it.next().ok_or("-f needs a file or glob")?.clone());
            }
            "--" => {
                // The rest is for `cargo test`, as cargo-mutants takes it.
                pass.push(a.clone());
                pass.extend(it.by_ref().cloned());
            }
            _ => pass.push(a.clone()),
        }
    }
    if packages.is_empty() {
        packages = MUTANT_PACKAGES.iter().map(|p| p.to_string()).collect();
    }
    let given = |flags: &[&str]| pass.iter().take_while(|a| *a != "--").any(|a| flags.iter().any(|f| a == f || a.starts_with(&format!("{f}="))));
    let mut cmd = Command::new(&cargo);
    cmd.arg("mutants");
    for p in &packages {
        cmd.args(["--package", p]);
    }
    // `--in-place` (mutating this tree, for a private clone with its build kept) runs one at a time.
    if !given(&["-j", "--jobs", "--in-place"]) {
        cmd.args(["--jobs", "1"]);
    }
    if !given(&["-t", "--timeout"]) {
        cmd.args(["--timeout", "120"]);
    }
    let status = cmd.args(&pass).status().map_err(|e| format!("cannot run cargo mutants: {e}"))?;
    // cargo-mutants exits 2 when mutants were missed, 3 on timeouts, 4 when the tree fails
    // its own tests unmutated.
    match status.code() {
        Some(0) => Ok(()),
        Some(2) => Err("some mutants were missed (see mutants.out/missed.txt)".into()),
        Some(3) => Err("some mutants timed out (see mutants.out/timeout.txt)".into()),
        Some(4) => Err("the unmutated tree fails its tests".into()),
        _ => Err(format!("cargo mutants failed ({status})")),
    }
}

/// The numeric literals of `text` before its `#[cfg(test)]` module, outside comments: (start,
/// end, literal) of each float (`2.51`, `0.003_130_8`, `1e-3` with a point) and hex constant.
fn numeric_literals(text: &str) -> Vec<(usize, usize, String)> {
    let code = &text[..text.find("#[cfg(test)]").unwrap_or(text.len())];
    let bytes = code.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if code[i..].starts_with("//") {
            i += code[i..].find('\n').unwrap_or(code.len() - i);
            continue;
        }
        if c == b'"' {
            // Skip string literals (escapes included).
            i += 1;
            while i < bytes.len() && bytes[i] != b'"' {
                i += if bytes[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            continue;
        }
        let starts_word = i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_' || bytes[i - 1] == b'.');
        if c.is_ascii_digit() && starts_word {
            let start = i;
            let hex = code[i..].starts_with("0x");
            if hex {
                i += 2;
            }
            while i < bytes.len() && (bytes[i].is_ascii_hexdigit() && hex || bytes[i].is_ascii_digit() || bytes[i] == b'_') {
                i += 1;
            }
            let mut float = false;
            if !hex && i + 1 < bytes.len() && bytes[i] == b'.' && bytes[i + 1].is_ascii_digit() {
                float = true;
                i += 1;
                while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'_') {
                    i += 1;
                }
                if i + 1 < bytes.len() && bytes[i] == b'e' {
                    i += 1;
                    while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'-') {
                        i += 1;
                    }
                }
            }
            let lit = code[start..i].trim_end_matches('_').to_string();
            if float || hex && lit.len() > 4 {
                found.push((start, start + lit.len(), lit));
            }
            continue;
        }
        i += 1;
    }
    found
}

/// The literal changed a little: a float × 1.002 (0 becomes 0.001), a hex constant with its
/// lowest bit flipped.
fn perturbed(lit: &str) -> String {
    let digits = lit.replace('_', "");
    if let Some(h) = digits.strip_prefix("0x") {
        return format!("{:#x}", u128::from_str_radix(h, 16).expect("hex literal") ^ 1);
    }
    let v: f64 = digits.parse().expect("float literal");
    let p = if v == 0.0 { 1e-3 } else { v * 1.002 };
    let s = format!("{p:?}");
    if s.contains('.') || s.contains('e') { s } else { format!("{s}.0") }
}

/// `mutants --constants -p PACKAGE FILE... [-- ARGS]`: cargo-mutants leaves numeric literals
/// alone, so this changes each float and hex literal of the files' non-test code by a little
/// (see `perturbed`), one at a time in a copy of the tracked tree, and runs `cargo test -p
/// PACKAGE ARGS` on each: a change the tests pass is printed as MISSED. Results go to
/// `mutants.out/constants.txt`; `--list` only lists the literals. The copy builds in
/// `target/mutants-constants/target` (or `CARGO_TARGET_DIR`), kept between runs.
fn constant_mutants(args: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let (mut package, mut files, mut test_args, mut list) = (None, Vec::new(), Vec::new(), false);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "-p" | "--package" => package = Some(it.next().ok_or("-p needs a package name")?.clone()),
            "--list" => list = true,
            "--" => test_args.extend(it.by_ref().cloned()),
            f => files.push(f.to_string()),
        }
    }
    if files.is_empty() {
        return Err("--constants needs the files whose literals to change".into());
    }
    if list {
        for f in &files {
            let text = std::fs::read_to_string(f).map_err(|e| format!("{f}: {e}"))?;
            for (start, _, lit) in numeric_literals(&text) {
                println!("{f}:{}: {lit} -> {}", text[..start].matches('\n').count() + 1, perturbed(&lit));
            }
        }
        return Ok(());
    }
    let package = package.ok_or("--constants needs -p PACKAGE")?;
    // A copy of the tracked files; its build directory persists under target/.
    let root = std::env::current_dir().map_err(|e| e.to_string())?;
    let copy = root.join("target/mutants-constants/tree");
    let listed = Command::new("git").args(["ls-files", "-z"]).output().map_err(|e| format!("cannot run git: {e}"))?;
    for f in listed.stdout.split(|&b| b == 0).filter(|f| !f.is_empty()) {
        let f = String::from_utf8_lossy(f).to_string();
        let to = copy.join(&f);
        std::fs::create_dir_all(to.parent().expect("a file has a parent")).map_err(|e| e.to_string())?;
        if root.join(&f).is_file() {
            std::fs::copy(root.join(&f), &to).map_err(|e| format!("{f}: {e}"))?;
        }
    }
    let test = |what: &str| -> Result<bool, String> {
        let out = Command::new(&cargo)
            .current_dir(&copy)
            .env("CARGO_TARGET_DIR", std::env::var_os("CARGO_TARGET_DIR").map_or(root.join("target/mutants-constants/target"), std::path::PathBuf::from))
            .args(["test", "-q", "-p", &package])
            .args(&test_args)
            .output()
            .map_err(|e| format!("cannot run cargo: {e}"))?;
        if !out.status.success() && String::from_utf8_lossy(&out.stderr).contains("could not compile") {
            return Err(format!("{what}: the build failed"));
        }
        Ok(out.status.success())
    };
    if !test("the unchanged tree")? {
        return Err("the unchanged tree fails its tests".into());
    }
    let mut lines = Vec::new();
    let (mut caught, mut missed) = (0, 0);
    for f in &files {
        let path = copy.join(f);
        let original = std::fs::read_to_string(&path).map_err(|e| format!("{f}: {e}"))?;
        for (start, end, lit) in numeric_literals(&original) {
            let line = original[..start].matches('\n').count() + 1;
            let new = perturbed(&lit);
            std::fs::write(&path, format!("{}{new}{}", &original[..start], &original[end..])).map_err(|e| e.to_string())?;
            let passed = test(&format!("{f}:{line}"));
            std::fs::write(&path, &original).map_err(|e| e.to_string())?;
            let outcome = match passed {
                Ok(true) => {
                    missed += 1;
                    "MISSED"
                }
                Ok(false) => {
                    caught += 1;
                    "caught"
                }
                Err(_) => "unviable",
            };
            let text = format!("{outcome:<8} {f}:{line}: {lit} -> {new}");
            println!("{text}");
            lines.push(text);
        }
    }
    std::fs::create_dir_all("mutants.out").map_err(|e| e.to_string())?;
    std::fs::write("mutants.out/constants.txt", lines.join("\n") + "\n").map_err(|e| e.to_string())?;
    println!("{} literals: {caught} caught, {missed} missed", lines.len());
    if missed == 0 { Ok(()) } else { Err(format!("{missed} changed constants were missed (mutants.out/constants.txt)")) }
}

fn cargo_bench() -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let status = Command::new(cargo).args(["bench", "-p", "mirage"]).status().map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("benchmarks failed ({status})")) }
}

/// Median of one criterion benchmark, in milliseconds.
fn median_ms(id: &str) -> Result<f64, String> {
    let path = Path::new("target/criterion").join(id).join("new/estimates.json");
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e} (run `cargo xtask bench` first)", path.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    v["median"]["point_estimate"].as_f64().map(|ns| ns / 1e6).ok_or_else(|| format!("{}: no median", path.display()))
}

/// The README's benchmark table, from the medians of the last `cargo bench -p mirage`.
fn bench_table() -> Result<(), String> {
    println!("| benchmark | median | derived |\n|---|---|---|");
    for n in [100, 1000, 10000] {
        let c = median_ms(&format!("compile/compile/{n}"))?;
        let all = median_ms(&format!("compile/parse_validate_compile/{n}"))?;
        println!("| compile, {n} nodes | {c:.3} ms | parse + validate + compile {all:.2} ms |");
    }
    for b in ["cpu", "gpu"] {
        let t = median_ms(&format!("overhead_per_pass_8x8/{b}"))?;
        println!("| host overhead per pass, {b} (64 Mix passes at 8×8) | {:.1} µs | {t:.3} ms per 64 |", t * 1e3 / 64.0);
    }
    let pixels = 1920.0 * 1080.0;
    let memcpy = median_ms("fullscreen_1080p/memcpy_rgba32f")?;
    let memcpy_gbs = 2.0 * pixels * 16.0 / (memcpy * 1e6);
    println!("| memcpy of a 1080p Rgba32Float image (one thread) | {memcpy:.2} ms | {memcpy_gbs:.1} GB/s read + write |");
    for b in ["cpu", "gpu"] {
        let one = median_ms(&format!("fullscreen_1080p/{b}_mix_chain/1"))?;
        let nine = median_ms(&format!("fullscreen_1080p/{b}_mix_chain/9"))?;
        let pass = (nine - one) / 8.0;
        let gbs = 48.0 * pixels / (pass * 1e6);
        println!(
            "| one 1080p Rgba32Float Mix pass, {b} | {pass:.2} ms | {:.0} Mpix/s, {gbs:.1} GB/s = {:.0} % of memcpy |",
            pixels / (pass * 1e3),
            100.0 * gbs / memcpy_gbs
        );
    }
    // Rasterisation: 3 spheres of 16,384 triangles + a floor, 512×512, into the G-buffer.
    let triangles = 3.0 * 16384.0 + 2.0;
    let raster_pixels = 512.0 * 512.0;
    let mut times = Vec::new();
    for b in ["cpu_1_thread", "cpu_2_threads", "gpu"] {
        let t = median_ms(&format!("raster_512/{b}"))?;
        times.push(t);
        println!("| raster 512×512, 49k triangles, {b} | {t:.2} ms | {:.2} M triangles/s, {:.1} Mpix/s |", triangles / (t * 1e3), raster_pixels / (t * 1e3));
    }
    println!("| raster: 2 threads against 1 | | {:.2}× |", times[0] / times[1]);
    println!("| raster: CPU (2 threads) against GPU on lavapipe | | {:.2}× the GPU's time |", times[1] / times[2]);
    for b in ["cpu_2_threads", "gpu"] {
        let live: Vec<f64> = ["depth", "depth_albedo", "all_8"].iter().map(|set| median_ms(&format!("raster_512_live/{b}_{set}"))).collect::<Result<_, _>>()?;
        println!(
            "| live outputs, raster 512×512, {b}: depth / depth + albedo / all 8 | {:.2} / {:.2} / {:.2} ms | all 8 is {:.1}× depth only |",
            live[0],
            live[1],
            live[2],
            live[2] / live[0]
        );
    }
    // Fusion: the peer scenes at 1080p, fused and unfused on both backends.
    for scene in ["fog_floor", "accum_sphere"] {
        let [fused, unfused, gpu_fused, gpu_unfused] = ["cpu_fused", "cpu_unfused", "gpu_fused", "gpu_unfused"].map(|b| median_ms(&format!("fusion_1080p/{scene}_{b}")));
        let (fused, unfused, gpu_fused, gpu_unfused) = (fused?, unfused?, gpu_fused?, gpu_unfused?);
        println!(
            "| fusion, peer scene {scene} 1080p: fused / unfused, CPU; GPU | {fused:.1} / {unfused:.1}; {gpu_fused:.1} / {gpu_unfused:.1} ms | fused takes {:.2}× the unfused time on the CPU, {:.2}× on the GPU |",
            fused / unfused,
            gpu_fused / gpu_unfused
        );
    }
    // WGSL-only nodes: the example Sepia from naga's IR on the CPU against the same formula in Rust.
    let [checker, native, wgsl, gpu] = ["cpu_checker_only", "cpu_native_sepia", "cpu_wgsl_sepia", "gpu_wgsl_sepia"].map(|b| median_ms(&format!("wgsl_512/{b}")));
    let (checker, native, wgsl, gpu) = (checker?, native?, wgsl?, gpu?);
    println!(
        "| WGSL Sepia 512×512 after a checker: CPU from naga's IR / native Rust kernel / GPU (checker alone {checker:.2} ms) | {wgsl:.2} / {native:.2} / {gpu:.2} ms | the IR's kernel takes {:.1}× the native kernel's time |",
        (wgsl - checker) / (native - checker).max(1e-6)
    );
    // Accumulation: N subframes against N × varying + invariant.
    let (t0, t1, t16) = (median_ms("accumulate_512/cpu/t0")?, median_ms("accumulate_512/cpu/t1")?, median_ms("accumulate_512/cpu/t16")?);
    let bound = t0 + 16.0 * (t1 - t0);
    println!("| 16 subframes (invariant {t0:.1} ms, one subframe {t1:.1} ms) | {t16:.1} ms | {:.2} of N × varying + invariant ({bound:.1} ms; target ≤ 1.1) |", t16 / bound);
    Ok(())
}
