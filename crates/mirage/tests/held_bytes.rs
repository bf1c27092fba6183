//! The memory report is what the CPU backend holds: every resource in its declared format (an
//! 8-bit image takes a quarter of an f32 one), fused intermediates in no image at all.

use mirage::Registry;
use mirage::testing::example_plans;
use mirage_cpu::CpuBackend;
use std::path::Path;
use std::sync::Arc;

#[test]
fn the_cpu_backend_holds_the_bytes_the_memory_report_counts() {
    let registry = Registry::with_builtins();
    let cpu = CpuBackend::new(registry.cpu.clone(), None).expect("CPU backend");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let (mut checked, mut narrow) = (0, 0);
    for (file, plan) in example_plans(&root, &registry, true) {
        for plan in [(*plan).clone(), plan.unfused()] {
            let memory = plan.memory;
            narrow += plan.slots.iter().any(|s| s.format.bytes_per_pixel() < 16) as usize;
            let execution = cpu.prepare(Arc::new(plan)).expect("prepares");
            assert_eq!(execution.held_bytes(), memory.aliased_bytes, "{}", file.display());
            checked += 1;
        }
    }
    assert!(checked >= 30, "only {checked} plans");
    assert!(narrow >= 4, "only {narrow} plans hold a resource in fewer than 16 bytes a pixel");
}
