//! `cargo xtask test`: make sure a Vulkan driver exists (Mesa's lavapipe where there is no
//! GPU), then run the whole test suite. The GPU backend is tested on every run: a machine with
//! no Vulkan driver gets one installed, and a missing adapter fails the tests.

use std::path::Path;
use std::process::{Command, ExitCode};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("test") => match ensure_vulkan_driver().and_then(|()| cargo_test(&args[1..])) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("xtask: {e}");
                ExitCode::FAILURE
            }
        },
        _ => {
            eprintln!("usage: cargo xtask test [-- extra cargo test arguments]");
            ExitCode::from(2)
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

fn cargo_test(extra: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let extra: Vec<&str> = extra.iter().map(String::as_str).filter(|a| *a != "--").collect();
    let status = Command::new(cargo)
        .args(["test", "--workspace"])
        .args(&extra)
        .status()
        .map_err(|e| format!("cannot run cargo: {e}"))?;
    if status.success() { Ok(()) } else { Err(format!("tests failed ({status})")) }
}
