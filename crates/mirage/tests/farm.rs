//! The render-farm templates of `crates/mirage/farm/`, checked by the real tools and run: the
//! Open Job Description template passes `openjd check` and, run with `openjd run`, writes the
//! same files as one direct `mirage run --frames`; the Kubernetes manifest validates against the
//! Kubernetes schemas (`kubernetes-validate --strict`, offline), and its pod script, run here for
//! every completion index, writes those same files. `cargo xtask test` installs the tools into
//! `target/farm-tools` where they are missing: a missing tool fails these tests, never skips them.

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
    let o = Command::new(tool("openjd"))
        .arg("run")
        .arg(&template)
        .arg("-p")
        .arg(format!("Graph={}", root().join(GRAPH).display()))
        .arg("-p")
        .arg(format!("OutDir={}", out.path().display()))
        .args(["-p", "FirstFrame=0", "-p", "LastFrame=9", "-p", "ChunkSize=4", "-p", "Backend=cpu"])
        .arg("-p")
        .arg(format!("Mirage={}", env!("CARGO_BIN_EXE_mirage")))
        .current_dir(root())
        .output()
        .unwrap();
    assert!(o.status.success() && text(&o).contains("Chunks run: 3"), "{}", text(&o));
    for chunk in ["frames 0..3", "frames 4..7", "frames 8..9"] {
        assert!(text(&o).contains(chunk), "{chunk}: {}", text(&o));
    }
    assert_eq!(files(out.path()), files(direct(0, 9).path()), "the template's chunks write the direct run's bytes");
    // Run again: every task finds its frames complete.
    let o = Command::new(tool("openjd"))
        .arg("run")
        .arg(&template)
        .arg("-p")
        .arg(format!("Graph={}", root().join(GRAPH).display()))
        .arg("-p")
        .arg(format!("OutDir={}", out.path().display()))
        .args(["-p", "FirstFrame=0", "-p", "LastFrame=9", "-p", "ChunkSize=4", "-p", "Backend=cpu"])
        .arg("-p")
        .arg(format!("Mirage={}", env!("CARGO_BIN_EXE_mirage")))
        .output()
        .unwrap();
    assert!(o.status.success() && text(&o).matches("0 rendered").count() == 3, "{}", text(&o));
}

#[test]
fn the_kubernetes_indexed_job_validates_and_its_pods_render_the_frames() {
    let manifest = root().join("crates/mirage/farm/kubernetes/frames-job.yaml");
    let o = Command::new(tool("kubernetes-validate")).arg("--strict").arg(&manifest).output().unwrap();
    assert!(o.status.success() && text(&o).contains("passed for resource job/mirage-frames"), "{}", text(&o));
    // The pod's script and environment, read from the manifest itself.
    let read = "import json, sys, yaml\njob = [d for d in yaml.safe_load_all(open(sys.argv[1])) if d['kind'] == 'Job'][0]\nc = job['spec']['template']['spec']['containers'][0]\nprint(json.dumps({'completions': job['spec']['completions'], 'mode': job['spec']['completionMode'], 'command': c['command'], 'args': c['args'], 'env': {e['name']: e['value'] for e in c['env']}}))";
    let o = Command::new(tool("python")).args(["-c", read]).arg(&manifest).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let job: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(job["mode"], "Indexed");
    let env = job["env"].as_object().unwrap();
    let number = |k: &str| env[k].as_str().unwrap().parse::<i64>().unwrap();
    let (first, last, chunk) = (number("FIRST_FRAME"), number("LAST_FRAME"), number("CHUNK_SIZE"));
    assert_eq!(job["completions"].as_i64().unwrap(), (last - first + 1 + chunk - 1) / chunk, "one completion per chunk");
    // Each pod of a shortened run (frames 0..9, chunks of 4: three pods), the manifest's own
    // script, mirage on the PATH, the shared volume a folder here.
    let out = tempfile::tempdir().unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_mirage")).parent().unwrap();
    let shell = job["command"][0].as_str().unwrap();
    assert_eq!(job["command"][1], "-c");
    for index in 0..3 {
        let mut pod = Command::new(shell);
        pod.arg("-c").arg(job["args"][0].as_str().unwrap());
        for (k, v) in env {
            pod.env(k, v.as_str().unwrap());
        }
        let o = pod
            .env("GRAPH", root().join(GRAPH))
            .env("OUT", out.path())
            .env("FIRST_FRAME", "0")
            .env("LAST_FRAME", "9")
            .env("CHUNK_SIZE", "4")
            .env("BACKEND", "cpu")
            .env("JOB_COMPLETION_INDEX", index.to_string())
            .env("PATH", format!("{}:{}", bin.display(), std::env::var("PATH").unwrap()))
            .output()
            .unwrap();
        assert!(o.status.success(), "pod {index}: {}", text(&o));
    }
    assert_eq!(files(out.path()), files(direct(0, 9).path()), "the pods write the direct run's bytes");
}
