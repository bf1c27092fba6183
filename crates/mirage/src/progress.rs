//! The progress bar of `mirage run`: one tick per top-level step and per subframe of a
//! top-level accumulation (what the executors report), with the elapsed time, the rate and the
//! time left; a Ctrl-C clears it from the line before the process ends.

use mirage_graph::Plan;

/// The bar for one run of `plan` (hidden where stderr is not a terminal).
pub fn run_bar(plan: &Plan) -> indicatif::ProgressBar {
    clear_on_interrupt();
    let bar = indicatif::ProgressBar::new(plan.progress_ticks());
    let style = indicatif::ProgressStyle::with_template("{bar:24} {pos}/{len} {elapsed} elapsed, {eta} left, {per_sec} {wide_msg}").unwrap_or_else(|_| indicatif::ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// On the first Ctrl-C, erases the bar's line, then ends the process as the signal would.
fn clear_on_interrupt() {
    #[cfg(unix)]
    {
        extern "C" fn on_interrupt(signal: libc::c_int) {
            const ERASE: &[u8] = b"\r\x1b[2K";
            // SAFETY: write, signal and raise are async-signal-safe.
            unsafe {
                libc::write(2, ERASE.as_ptr().cast(), ERASE.len());
                libc::signal(signal, libc::SIG_DFL);
                libc::raise(signal);
            }
        }
        static INSTALLED: std::sync::Once = std::sync::Once::new();
        INSTALLED.call_once(|| {
            // SAFETY: installs a handler that only calls async-signal-safe functions.
            unsafe { libc::signal(libc::SIGINT, on_interrupt as *const () as libc::sighandler_t) };
        });
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_run_ticks_once_per_top_step_and_once_per_subframe_of_a_top_accumulation() {
        let registry = crate::Registry::with_builtins();
        let text = r#"Graph(size: (8, 8), scene: Scene(cameras: { "main": (position: (0, 0, 3), look_at: (0, 0, 0)) }, materials: { "m": (base_color: (1, 1, 1)) }, objects: { "b": (mesh: Sphere(radius: 1), material: "m") }),
            nodes: { "g": Raster, "s": Shade(gbuffer: "g"), "acc": Accumulate(input: "s", subframes: 12), "t": Tonemap(input: "acc") },
            outputs: { "o": "t" })"#;
        let plan = crate::load_text("t.ron", text.to_string(), &registry).expect("loads").plan;
        // The accumulation and the tone map at the top, the raster and shading inside the loop.
        assert_eq!(plan.top_steps.len(), 2, "{plan}");
        assert_eq!(plan.progress_ticks(), 2 + 12);
        // As many as the executor reports.
        let mut reported = 0;
        crate::Backend::cpu(&registry, None).unwrap().prepare(plan.clone()).unwrap().run(&Default::default(), |_, _| reported += 1).unwrap();
        assert_eq!(reported, plan.progress_ticks());
    }
}
