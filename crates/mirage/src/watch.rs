//! `mirage watch GRAPH`: a graph run now, and again whenever it or a file it reads changes
//! (notify: inotify on Linux), for people writing pipeline files. A run that fails says why and
//! the watch goes on; an edit that names new files has them watched from its run on.

use crate::{Loaded, MirageError};
use mirage_graph::ParamValue;
use notify::event::{EventKind, ModifyKind};
use notify::{RecursiveMode, Watcher};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc::RecvTimeoutError;
use std::time::{Duration, Instant};

/// How long the watched files must be still before a run: an editor's save is several events.
const QUIET: Duration = Duration::from_millis(150);

/// The files a loaded graph reads: the graph file, its scene file and WGSL plugins (the texts
/// its diagnostics point into), every path parameter, and every file the scene names
/// (textures, OBJ meshes, the environment map).
pub fn files_read(loaded: &Loaded) -> BTreeSet<PathBuf> {
    let mut files: BTreeSet<PathBuf> = loaded.sources.paths().map(Path::to_path_buf).collect();
    fn paths(value: &ParamValue, out: &mut BTreeSet<PathBuf>) {
        match value {
            ParamValue::Path(p) => {
                out.insert(p.clone());
            }
            ParamValue::Enum { fields, .. } => fields.iter().for_each(|(_, v)| paths(v, out)),
            _ => {}
        }
    }
    for node in loaded.graph.dag.node_weights() {
        node.params.iter().for_each(|(_, v)| paths(v, &mut files));
    }
    if let Some(scene) = &loaded.graph.scene {
        files.extend(scene.files.iter().cloned());
    }
    files.into_iter().map(|f| std::path::absolute(&f).unwrap_or(f)).collect()
}

/// Runs `run` (which returns the files the run read, or why it failed and the files it knows
/// of), then waits for one of those files to change and runs it again, until the process ends.
/// `report` shows a failed run's error. An editor's save comes as several events (a write, or a
/// new file renamed over the old one): they are taken together, 150 ms after the last.
pub fn watch(mut run: impl FnMut() -> Result<BTreeSet<PathBuf>, (MirageError, BTreeSet<PathBuf>)>, report: impl Fn(&MirageError)) -> Result<(), MirageError> {
    let env = |e: notify::Error| MirageError::Environment(format!("cannot watch files: {e}"));
    let (tx, rx) = std::sync::mpsc::channel();
    let mut watcher = notify::recommended_watcher(tx).map_err(env)?;
    let mut watched_dirs: BTreeSet<PathBuf> = BTreeSet::new();
    loop {
        let files = match run() {
            Ok(files) => files,
            Err((e, files)) => {
                report(&e);
                files
            }
        };
        // Directories, not the files: a file replaced by a rename would lose its watch.
        let dirs: BTreeSet<PathBuf> = files.iter().filter_map(|f| f.parent().map(Path::to_path_buf)).collect();
        for gone in watched_dirs.difference(&dirs) {
            let _ = watcher.unwatch(gone);
        }
        for new in dirs.difference(&watched_dirs) {
            watcher.watch(new, RecursiveMode::NonRecursive).map_err(env)?;
        }
        watched_dirs = dirs;
        eprintln!("watching {} files; edit one to run again (Ctrl-C ends)", files.len());
        // Changes to a watched file only: the run's own reads (open, access), and whatever else
        // happens in those folders (a log being written and read), are events too.
        let relevant = |event: &notify::Result<notify::Event>| {
            event.as_ref().is_ok_and(|e| {
                matches!(e.kind, EventKind::Create(_) | EventKind::Remove(_) | EventKind::Modify(ModifyKind::Data(_) | ModifyKind::Name(_) | ModifyKind::Any)) && e.paths.iter().any(|p| files.contains(p))
            })
        };
        let stopped = || MirageError::Internal("the file watcher stopped".into());
        while !relevant(&rx.recv().map_err(|_| stopped())?) {}
        // Then until the watched files have been quiet for a moment.
        let mut quiet_until = Instant::now() + QUIET;
        loop {
            match rx.recv_timeout(quiet_until.saturating_duration_since(Instant::now())) {
                Ok(event) if relevant(&event) => quiet_until = Instant::now() + QUIET,
                Ok(_) => {}
                Err(RecvTimeoutError::Timeout) => break,
                Err(RecvTimeoutError::Disconnected) => return Err(stopped()),
            }
        }
        eprintln!("a file changed: running again");
    }
}
