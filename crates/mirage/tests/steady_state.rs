//! The steady state: once an execution has run, running it again into the same outputs
//! allocates no image memory, nor anything large enough to take fresh pages, on both backends.
//! A counting allocator watches every allocation of the thread that runs the execution and of
//! the CPU backend's pool (not the other test's thread, nor the harness capturing output).

use mirage::backend::Backend;
use mirage::{Registry, load_graph};
use mirage_graph::Limits;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::cell::Cell;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static BYTES: AtomicU64 = AtomicU64::new(0);
static LARGEST: AtomicU64 = AtomicU64::new(0);

thread_local! {
    /// Whether this thread's allocations count: 1 yes (the measuring thread, the CPU backend's
    /// pool), 2 no (the other test's thread, the test harness capturing output), 0 not known yet.
    static COUNTED: Cell<u8> = const { Cell::new(0) };
    static ASKING: Cell<bool> = const { Cell::new(false) };
}

fn counted_thread() -> bool {
    match COUNTED.get() {
        1 => true,
        2 => false,
        // The thread's name may take an allocation the first time: not counted, not recursed.
        _ if ASKING.replace(true) => false,
        _ => {
            let pool = std::thread::current().name().is_some_and(|n| n.starts_with("mirage-cpu-"));
            ASKING.set(false);
            COUNTED.set(if pool { 1 } else { 2 });
            pool
        }
    }
}

fn count(size: usize) {
    if COUNTING.load(Ordering::Relaxed) && counted_thread() {
        BYTES.fetch_add(size as u64, Ordering::Relaxed);
        LARGEST.fetch_max(size as u64, Ordering::Relaxed);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count(layout.size());
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count(new_size);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// One graph at a time (the counters are global, and the tests run in parallel).
static SERIAL: Mutex<()> = Mutex::new(());

/// (bytes, largest allocation) of the third run of `graph` on `backend`, and one image's bytes.
fn third_run(backend: &Backend, graph: &str) -> (u64, u64, u64) {
    // First: the other test's loading and compiling would count in this one's run.
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let registry = Registry::with_builtins();
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(graph);
    let plan = load_graph(&path, &registry, &[], &Limits::default()).expect("loads").plan;
    let image = plan.size.0 as u64 * plan.size.1 as u64 * 16;
    let mut exec = backend.prepare(plan).expect("prepares");
    let mut outputs = Vec::new();
    for _ in 0..2 {
        exec.run_into(&Default::default(), |_, _| {}, &mut outputs).expect("runs");
    }
    let before = outputs.clone();
    BYTES.store(0, Ordering::Relaxed);
    LARGEST.store(0, Ordering::Relaxed);
    COUNTED.set(1);
    COUNTING.store(true, Ordering::Relaxed);
    let result = exec.run_into(&Default::default(), |_, _| {}, &mut outputs);
    COUNTING.store(false, Ordering::Relaxed);
    COUNTED.set(0);
    result.expect("runs");
    assert_eq!(outputs, before, "{graph}: a repeated run gives the same images");
    (BYTES.load(Ordering::Relaxed), LARGEST.load(Ordering::Relaxed), image)
}

fn check(backend: &Backend) {
    for graph in ["graphs/fog_exp2.ron", "graphs/accum_antialias.ron", "graphs/checker_over_gradient.ron"] {
        let (bytes, largest, image) = third_run(backend, graph);
        println!("{} {graph}: {bytes} bytes allocated, largest {largest}, image {image}", backend.name());
        // Bookkeeping only (task lists, per-subframe closures, command buffers): nothing as
        // large as glibc's mmap threshold (128 KiB), the size from which an allocation gets
        // fresh pages, and so page faults, every time.
        assert!(largest < 128 << 10, "{} {graph}: an allocation of {largest} bytes (an image is {image})", backend.name());
        // On the CPU little else either, 16 subframes included: per-task lists and closures
        // (measured 9 KB for the fog graph, 64 KB for 16 subframes of accumulation). wgpu's
        // per-submission bookkeeping is its own (measured 21 KB and 257 KB).
        if backend.name() == "cpu" {
            assert!(bytes < image / 2, "cpu {graph}: {bytes} bytes allocated in one run (an image is {image})");
        }
    }
}

#[test]
fn a_repeated_cpu_run_allocates_no_image_memory() {
    check(&Backend::cpu(&Registry::with_builtins(), None).expect("cpu"));
}

#[test]
fn a_repeated_gpu_run_allocates_no_image_memory() {
    check(&Backend::gpu(&Registry::with_builtins()).expect("a GPU adapter (lavapipe where there is no GPU)"));
}
