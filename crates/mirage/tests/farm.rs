//! The render-farm templates of `crates/mirage/farm/`, checked by the real tools and run. The Open
//! Job Description templates pass `openjd check` and, run with `openjd run`, write what direct
//! runs write: the frame template the files of one `mirage run --frames`, the split-accumulation
//! template (partials, then a dependent merge step) the unsplit run's outputs. The Kubernetes
//! manifests validate against the Kubernetes schemas (`kubernetes-validate --strict`, offline),
//! and their pod scripts, run here for every completion index, do the same. `cargo xtask test`
//! installs the tools into `target/farm-tools` where they are missing: a missing tool fails
//! these tests, never skips them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap()
}

fn tool(name: &str) -> PathBuf {
    let path = root().join("target/farm-tools/bin").join(name);
    assert!(path.exists(), "{} is missing: `cargo xtask test` installs it (openjd-cli, kubernetes-validate)", path.display());
    path
}

fn text(o: &Output) -> String {
    format!("{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr))
}

const GRAPH: &str = "graphs/accum_motion_blur.ron";

/// Every file in `dir`, by name, with its bytes.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut f: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap()).map(|e| (e.file_name().into_string().unwrap(), std::fs::read(e.path()).unwrap())).collect();
    f.sort();
    f
}

/// Frames `first..last` rendered directly, at 24 fps on the CPU.
fn direct(first: i64, last: i64) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["run", GRAPH, "--backend", "cpu", "--fps", "24", "--frames", &format!("{first}..{last}"), "--out"])
        .arg(dir.path())
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    dir
}

#[test]
fn the_openjd_frame_template_checks_and_runs_in_chunks_to_the_direct_runs_files() {
    let template = root().join("crates/mirage/farm/openjd/frames.yaml");
    let o = Command::new(tool("openjd")).arg("check").arg(&template).output().unwrap();
    assert!(o.status.success() && text(&o).contains("passes validation"), "{}", text(&o));
    // Ten frames in chunks of four: three tasks, the last of two frames.
    let out = tempfile::tempdir().unwrap();
    let run = || {
        let params = [format!("Graph={}", root().join(GRAPH).display()), format!("OutDir={}", out.path().display()), "FirstFrame=0".into(), "LastFrame=9".into(), "ChunkSize=4".into(), "Backend=cpu".into()];
        openjd_run(&template, None, &params)
    };
    let o = run();
    assert!(o.status.success() && text(&o).contains("Chunks run: 3"), "{}", text(&o));
    for chunk in ["frames 0..3", "frames 4..7", "frames 8..9"] {
        assert!(text(&o).contains(chunk), "{chunk}: {}", text(&o));
    }
    assert_eq!(files(out.path()), files(direct(0, 9).path()), "the template's chunks write the direct run's bytes");
    // Run again: every task finds its frames complete.
    let o = run();
    assert!(o.status.success() && text(&o).matches("0 rendered").count() == 3, "{}", text(&o));
}

#[test]
fn the_kubernetes_indexed_job_validates_and_its_pods_render_the_frames() {
    let manifest = root().join("crates/mirage/farm/kubernetes/frames-job.yaml");
    let o = Command::new(tool("kubernetes-validate")).arg("--strict").arg(&manifest).output().unwrap();
    assert!(o.status.success() && text(&o).contains("passed for resource job/mirage-frames"), "{}", text(&o));
    let job = read_job(&manifest, "mirage-frames");
    assert_eq!(job["mode"], "Indexed");
    let env = job["env"].as_object().unwrap();
    let number = |k: &str| env[k].as_str().unwrap().parse::<i64>().unwrap();
    let (first, last, chunk) = (number("FIRST_FRAME"), number("LAST_FRAME"), number("CHUNK_SIZE"));
    assert_eq!(job["completions"].as_i64().unwrap(), (last - first + 1 + chunk - 1) / chunk, "one completion per chunk");
    // Each pod of a shortened run (frames 0..9, chunks of 4: three pods), the manifest's own
    // script, mirage on the PATH, the shared volume a folder here.
    let out = tempfile::tempdir().unwrap();
    for index in 0..3 {
        let vars = [("GRAPH", root().join(GRAPH).display().to_string()), ("OUT", out.path().display().to_string()), ("FIRST_FRAME", "0".into()), ("LAST_FRAME", "9".into()), ("CHUNK_SIZE", "4".into()), ("BACKEND", "cpu".into())];
        run_pod(&job, Some(index), &vars);
    }
    assert_eq!(files(out.path()), files(direct(0, 9).path()), "the pods write the direct run's bytes");
}

/// `openjd run TEMPLATE` with job parameters `params` and this build's mirage, the whole job
/// (`step`: that step and what it depends on).
fn openjd_run(template: &Path, step: Option<&str>, params: &[String]) -> Output {
    let mut c = Command::new(tool("openjd"));
    c.arg("run").arg(template);
    if let Some(step) = step {
        c.args(["--step", step, "--run-dependencies"]);
    }
    for p in params.iter().cloned().chain([format!("Mirage={}", env!("CARGO_BIN_EXE_mirage"))]) {
        c.arg("-p").arg(p);
    }
    c.output().unwrap()
}

/// A Job of a Kubernetes manifest, read with PyYAML: its completion mode and count, and its
/// container's command, script and environment.
fn read_job(manifest: &Path, name: &str) -> serde_json::Value {
    let read = "import json, sys, yaml\njob = [d for d in yaml.safe_load_all(open(sys.argv[1])) if d['kind'] == 'Job' and d['metadata']['name'] == sys.argv[2]][0]\nc = job['spec']['template']['spec']['containers'][0]\nprint(json.dumps({'completions': job['spec'].get('completions'), 'mode': job['spec'].get('completionMode'), 'command': c['command'], 'args': c['args'], 'env': {e['name']: e['value'] for e in c['env']}}))";
    let o = Command::new(tool("python")).args(["-c", read]).arg(manifest).arg(name).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// Runs a Job's pod script here, as the pod with completion `index` would (mirage on the PATH),
/// with the manifest's environment and then `vars` (paths of this machine, a shorter run).
fn run_pod(job: &serde_json::Value, index: Option<usize>, vars: &[(&str, String)]) {
    let bin = Path::new(env!("CARGO_BIN_EXE_mirage")).parent().unwrap();
    assert_eq!(job["command"][1], "-c");
    let mut pod = Command::new(job["command"][0].as_str().unwrap());
    pod.arg("-c").arg(job["args"][0].as_str().unwrap());
    for (k, v) in job["env"].as_object().unwrap() {
        pod.env(k, v.as_str().unwrap());
    }
    for (k, v) in vars {
        pod.env(k, v);
    }
    if let Some(i) = index {
        pod.env("JOB_COMPLETION_INDEX", i.to_string());
    }
    let o = pod.env("PATH", format!("{}:{}", bin.display(), std::env::var("PATH").unwrap())).output().unwrap();
    assert!(o.status.success(), "pod {index:?}: {}", text(&o));
}

/// A 64-subframe motion blur with a Kahan buffer, small: what the split templates render.
fn split_graph(dir: &Path) -> PathBuf {
    let path = dir.join("split.ron");
    let source = std::fs::read_to_string(root().join(GRAPH)).unwrap();
    let scene = root().join("graphs/scenes/gallery.ron");
    let text = source
        .replace("size: (256, 160)", "size: (64, 40)")
        .replace(r#"scene: "scenes/gallery.ron""#, &format!("scene: {scene:?}"))
        .replace("subframes: 32", "subframes: 64, buffer: Kahan");
    assert!(text.contains("buffer: Kahan") && text.contains("(64, 40)"), "the example changed: {text}");
    std::fs::write(&path, text).unwrap();
    path
}

/// The unsplit run of [`split_graph`].
fn unsplit(graph: &Path) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_mirage")).args(["run", "--backend", "cpu", "--out"]).arg(dir.path()).arg(graph).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    dir
}

/// Whether the merged outputs are the unsplit run's: the tone-mapped PNG byte for byte, the
/// linear EXR within 1 ulp.
fn same_as_unsplit(merged: &Path, whole: &Path) {
    assert_eq!(std::fs::read(merged.join("beauty.png")).unwrap(), std::fs::read(whole.join("beauty.png")).unwrap());
    let (a, b) = (mirage_core::io::load_data_within(&merged.join("linear.exr"), 1 << 24).unwrap(), mirage_core::io::load_data_within(&whole.join("linear.exr"), 1 << 24).unwrap());
    let ulps = a.pixels().iter().zip(b.pixels()).flat_map(|(p, q)| p.iter().zip(q).map(|(x, y)| (x.to_bits() as i64 - y.to_bits() as i64).abs())).max().unwrap();
    assert!(ulps <= 1, "{ulps} ulps from the unsplit run");
}

#[test]
fn the_openjd_split_accumulation_template_renders_partials_then_merges_them() {
    let template = root().join("crates/mirage/farm/openjd/split-accumulation.yaml");
    let o = Command::new(tool("openjd")).arg("check").arg(&template).output().unwrap();
    assert!(o.status.success() && text(&o).contains("passes validation"), "{}", text(&o));
    let dir = tempfile::tempdir().unwrap();
    let graph = split_graph(dir.path());
    let (parts, out) = (dir.path().join("parts"), dir.path().join("out"));
    // 64 subframes in chunks of 24: three partial tasks (24, 24, 16), then the merge.
    let params = [format!("Graph={}", graph.display()), format!("WorkDir={}", parts.display()), format!("OutDir={}", out.display()), "LastSubframe=63".into(), "ChunkSize=24".into(), "Backend=cpu".into()];
    let o = openjd_run(&template, Some("Merge"), &params);
    assert!(o.status.success() && text(&o).contains("Chunks run: 4"), "{}", text(&o));
    let mut folders: Vec<String> = std::fs::read_dir(&parts).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    folders.sort();
    assert_eq!(folders, ["part-0", "part-24", "part-48"]);
    same_as_unsplit(&out, unsplit(&graph).path());
}

#[test]
fn the_kubernetes_split_accumulation_jobs_validate_and_their_pods_merge_to_the_unsplit_run() {
    let manifest = root().join("crates/mirage/farm/kubernetes/split-accumulation-jobs.yaml");
    let o = Command::new(tool("kubernetes-validate")).arg("--strict").arg(&manifest).output().unwrap();
    assert!(o.status.success() && text(&o).contains("passed for resource job/mirage-partials") && text(&o).contains("passed for resource job/mirage-merge"), "{}", text(&o));
    let partials = read_job(&manifest, "mirage-partials");
    assert_eq!(partials["mode"], "Indexed");
    let env = partials["env"].as_object().unwrap();
    let number = |k: &str| env[k].as_str().unwrap().parse::<i64>().unwrap();
    assert_eq!(partials["completions"].as_i64().unwrap(), (number("SUBFRAMES") + number("CHUNK_SIZE") - 1) / number("CHUNK_SIZE"), "one completion per chunk");
    let dir = tempfile::tempdir().unwrap();
    let graph = split_graph(dir.path());
    let (parts, out) = (dir.path().join("parts"), dir.path().join("out"));
    for index in 0..3 {
        let vars = [("GRAPH", graph.display().to_string()), ("PARTS", parts.display().to_string()), ("SUBFRAMES", "64".into()), ("CHUNK_SIZE", "24".into()), ("BACKEND", "cpu".into())];
        run_pod(&partials, Some(index), &vars);
    }
    let merge = read_job(&manifest, "mirage-merge");
    run_pod(&merge, None, &[("PARTS", parts.display().to_string()), ("OUT", out.display().to_string()), ("BACKEND", "cpu".into())]);
    same_as_unsplit(&out, unsplit(&graph).path());
}
