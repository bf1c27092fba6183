//! `mirage-fuzz [--runs N] [--seed S] [--findings DIR]`: the fuzz loop with the counting
//! allocator installed; exits 1 if any input did harm, writing each one to DIR.

use mirage_fuzz::Fuzzer;
use mirage_fuzz::alloc::Counting;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| args.iter().position(|a| a == flag).and_then(|i| args.get(i + 1)).cloned();
    let runs: u64 = value("--runs").and_then(|v| v.parse().ok()).unwrap_or(100_000);
    let seed: u64 = value("--seed").and_then(|v| v.parse().ok()).unwrap_or(1);
    let findings_dir = PathBuf::from(value("--findings").unwrap_or_else(|| "target/fuzz-findings".into()));
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut fuzzer = match Fuzzer::new(&root, seed) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("mirage-fuzz: cannot set up: {e}");
            return ExitCode::from(2);
        }
    };
    eprintln!("mirage-fuzz: {} graph seeds, {runs} executions, seed {seed}", fuzzer.graph_seed_count());
    let started = Instant::now();
    let mut findings = Vec::new();
    let chunk = 10_000;
    let mut done = 0;
    while done < runs {
        let n = chunk.min(runs - done);
        findings.extend(fuzzer.run(n));
        done += n;
        let c = fuzzer.counts;
        eprintln!("  {done} executions ({} accepted, {} of them run, {} on the GPU too, {} rejected), {} findings, {:.0} s", c.accepted, c.ran, c.ran_gpu, c.rejected, findings.len(), started.elapsed().as_secs_f64());
    }
    let c = fuzzer.counts;
    println!("{} executions in {:.1} s: {} accepted ({} run on the CPU backend, {} of them on the GPU backend too), {} rejected, {} findings", c.executions, started.elapsed().as_secs_f64(), c.accepted, c.ran, c.ran_gpu, c.rejected, findings.len());
    if findings.is_empty() {
        return ExitCode::SUCCESS;
    }
    let _ = std::fs::create_dir_all(&findings_dir);
    for (i, f) in findings.iter().enumerate() {
        let path = findings_dir.join(format!("{i:04}-{}", f.target));
        let _ = std::fs::write(&path, &f.input);
        println!("{}: {} ({})", f.target, f.what, path.display());
    }
    ExitCode::FAILURE
}
