//! Split accumulations: `mirage run GRAPH --subframes A..B --partial DIR` renders subframes A to
//! B of every `Accumulate` of a graph and writes their weighted partial sums; `mirage merge
//! DIR… --out OUT` adds the partials of a whole run and finishes the graph from there.
//!
//! A partial is a folder: per accumulation `NODE.sum.exr` (the weighted sum of its subframes,
//! each weighted as in the whole run, f32) and `NODE.residual.exr` (how far that f32 sum is from
//! the buffer's exact one, so that sum − residual is the partial sum to ~2^-48 with a Kahan or
//! Float64 buffer), and `partial.ron`, written last: the graph, its `--set` overrides, a
//! fingerprint of every text the graph was read from and of its compiled plan, the
//! accumulations with their subframe counts, the range, and each accumulation's weight in it. A folder with `partial.ron` is a
//! complete partial (every file is written whole and renamed into place, the manifest after the
//! images). The merge adds the parts in f64, so that any split gives the single run's values to
//! 1 ulp of f32, then runs the graph with each accumulation replaced by its merged image.

use crate::frames::FrameRange;
use crate::load::{load_graph, load_graph_edited};
use crate::{Backend, MirageError, Override, Registry};
use mirage_core::RgbaImage;
use mirage_core::io::FileFormat;
use mirage_graph::document::OutputDecl;
use mirage_graph::{Limits, Plan};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `partial.ron`: what a partial holds and what it was rendered from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The graph file, as the partial run was given it.
    pub graph: PathBuf,
    /// `NODE.PARAM=VALUE` overrides of the run.
    pub overrides: Vec<String>,
    /// FNV-1a (64 bits, hex) of the graph's texts (graph and scene files, overrides) and its plan.
    pub fingerprint: String,
    /// Every `Accumulate` step: its node and its subframes.
    pub accumulations: Vec<(String, usize)>,
    /// The subframes this partial holds, both included.
    pub first: usize,
    pub last: usize,
    /// Per accumulation, the sum of its weights over this partial's subframes (each as in the
    /// whole run, whose weights sum to 1): what the partial sum is a share of.
    pub weights: Vec<f64>,
}

const MANIFEST: &str = "partial.ron";

/// The fingerprint of a loaded graph: its texts and its compiled plan.
fn fingerprint(loaded: &crate::Loaded) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
        // A separator, so that texts cannot run into each other.
        h = (h ^ 0xff).wrapping_mul(0x0000_0100_0000_01b3);
    };
    for text in loaded.sources.texts() {
        eat(text.as_bytes());
    }
    eat(loaded.plan.to_json().as_bytes());
    format!("{h:016x}")
}

fn override_text(o: &Override) -> String {
    format!("{}.{}={}", o.node, o.param, o.value)
}

/// The accumulations of `plan` that can be split, with their subframes' weights.
fn accumulations(plan: &Plan) -> Result<Vec<(String, Vec<f32>)>, MirageError> {
    let steps: Vec<_> = plan.steps.iter().filter(|s| s.kind == "Accumulate").collect();
    if steps.is_empty() {
        return Err(MirageError::User("--partial: the graph has no Accumulate node: there is nothing to split into subframes".into()));
    }
    steps
        .iter()
        .map(|s| mirage_nodes::splittable_subframes(&s.params).map(|n| (s.node.clone(), n)).map_err(|why| MirageError::User(format!("--partial: `{}` cannot be split: {why}", s.node))))
        .collect()
}

fn env(what: String) -> MirageError {
    MirageError::Environment(what)
}

/// Writes `text` whole to `path` or not at all.
fn write_whole(path: &Path, text: &str) -> Result<(), MirageError> {
    let tmp = path.with_extension(format!("{}.tmp", std::process::id()));
    std::fs::write(&tmp, text).and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| env(format!("cannot write `{}`: {e}", path.display())))
}

/// `mirage run GRAPH --subframes A..B --partial DIR`: the partial sums of subframes A to B of
/// every accumulation into `dir` (skipped where `dir` holds that partial complete, unless
/// `force`). Returns the manifest.
pub fn run_partial(registry: &Registry, graph: &Path, overrides: &[Override], backend: &Backend, range: FrameRange, dir: &Path, force: bool, limits: &Limits) -> Result<Manifest, MirageError> {
    let (first, last) = (usize::try_from(range.first), usize::try_from(range.last));
    let (Ok(first), Ok(last)) = (first, last) else {
        return Err(MirageError::User(format!("--subframes {}..{}: subframes count from 0", range.first, range.last)));
    };
    let whole = load_graph(graph, &registry, overrides, limits)?;
    crate::output::ensure_writable_dir(dir)?;
    let weighted = accumulations(&whole.plan)?;
    for (node, w) in &weighted {
        if last >= w.len() {
            return Err(MirageError::User(format!("--subframes {first}..{last}: `{node}` has {} subframes, 0..{}", w.len(), w.len() - 1)));
        }
    }
    let weights = weighted.iter().map(|(_, w)| w[first..=last].iter().map(|&x| f64::from(x)).sum()).collect();
    let accumulations = weighted.into_iter().map(|(node, w)| (node, w.len())).collect();
    let manifest = Manifest { graph: graph.to_path_buf(), overrides: overrides.iter().map(override_text).collect(), fingerprint: fingerprint(&whole), accumulations, first, last, weights };
    if !force && read_manifest(dir).is_ok_and(|m| m == manifest) {
        eprintln!("{}: partial {first}..{last} complete, skipped", dir.display());
        return Ok(manifest);
    }
    // Each accumulation takes its range, its sum stored in f32 whatever its declared format (the
    // merge rounds the whole sum to that format once, as the single run does); the graph's
    // outputs are the accumulations' sums.
    let mut partial = overrides.to_vec();
    for (node, _) in &manifest.accumulations {
        partial.push(Override { node: node.clone(), param: "partial".into(), value: format!("Range(first: {first}, last: {last})") });
        partial.push(Override { node: node.clone(), param: "format".into(), value: "Rgba32Float".into() });
    }
    let loaded = load_graph_edited(graph, &registry, &partial, limits, |doc| {
        doc.outputs = manifest
            .accumulations
            .iter()
            .flat_map(|(node, _)| {
                [("sum", node.clone()), ("residual", format!("{node}.residual"))].map(|(what, reference)| OutputDecl {
                    name: format!("{node}.{what}"),
                    name_span: None,
                    reference,
                    reference_span: None,
                    format: FileFormat::EXR,
                    file: format!("{node}.{what}.exr"),
                })
            })
            .collect();
        Ok(())
    })?;
    let images = backend.prepare(loaded.plan.clone())?.render(&mirage_core::SubframeContext::default())?;
    let _ = std::fs::remove_file(dir.join(MANIFEST));
    crate::output::write_outputs(&loaded.plan, &images, dir)?;
    let text = ron::ser::to_string_pretty(&manifest, ron::ser::PrettyConfig::default()).map_err(|e| MirageError::Internal(e.to_string()))?;
    write_whole(&dir.join(MANIFEST), &text)?;
    Ok(manifest)
}

fn read_manifest(dir: &Path) -> Result<Manifest, MirageError> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| MirageError::User(format!("`{}` is not a complete partial: cannot read {}: {e}", dir.display(), path.display())))?;
    ron::from_str(&text).map_err(|e| MirageError::User(format!("{}: not a partial's manifest: {e}", path.display())))
}

/// Reads an EXR the partial run wrote, as it stores it.
fn read_exr(path: &Path, limits: &Limits) -> Result<RgbaImage, MirageError> {
    mirage_core::io::load_data_within(path, limits.inputs.image_pixels).map_err(|e| MirageError::User(format!("partial: {e}")))
}

/// `mirage merge DIR… --out OUT`: the partials of one run, checked to be of one graph and to
/// cover every subframe once, added up, and the graph finished from the merged accumulations on
/// `backend`; writes the graph's outputs into `out`.
pub fn merge(registry: &Registry, dirs: &[PathBuf], out: &Path, backend: &Backend, limits: &Limits) -> Result<Vec<PathBuf>, MirageError> {
    let manifests: Vec<(PathBuf, Manifest)> = dirs.iter().map(|d| read_manifest(d).map(|m| (d.clone(), m))).collect::<Result<_, _>>()?;
    let Some((first_dir, m0)) = manifests.first().cloned() else {
        return Err(MirageError::User("mirage merge: no partials given".into()));
    };
    for (dir, m) in &manifests[1..] {
        let what = if m.graph != m0.graph {
            Some(format!("graph {} against {}", m.graph.display(), m0.graph.display()))
        } else if m.overrides != m0.overrides {
            Some(format!("overrides {:?} against {:?}", m.overrides, m0.overrides))
        } else if m.accumulations != m0.accumulations {
            Some(format!("accumulations {:?} against {:?}", m.accumulations, m0.accumulations))
        } else if m.fingerprint != m0.fingerprint {
            Some(format!("fingerprint {} against {} (the graph, a scene or an override changed between the runs)", m.fingerprint, m0.fingerprint))
        } else {
            None
        };
        if let Some(what) = what {
            return Err(MirageError::User(format!("mirage merge: {} and {} are partials of different runs: {what}", dir.display(), first_dir.display())));
        }
    }
    // Every subframe exactly once.
    let n = m0.accumulations[0].1;
    let mut by_first: Vec<&(PathBuf, Manifest)> = manifests.iter().collect();
    by_first.sort_by_key(|(_, m)| (m.first, m.last));
    let mut next = 0usize;
    let mut previous: Option<&PathBuf> = None;
    for (dir, m) in &by_first {
        if m.first > next {
            return Err(MirageError::User(format!("mirage merge: subframes {next}..{} are in no partial given", m.first - 1)));
        }
        if m.first < next {
            let other = previous.map_or(String::new(), |p| format!(" and {}", p.display()));
            return Err(MirageError::User(format!("mirage merge: subframes {}..{} are in {}{other}: the partials overlap", m.first, (next - 1).min(m.last), dir.display())));
        }
        next = m.last + 1;
        previous = Some(dir);
    }
    if next < n {
        return Err(MirageError::User(format!("mirage merge: subframes {next}..{} are in no partial given", n - 1)));
    }
    // The graph as it is now must be the graph the partials were rendered from.
    let overrides: Vec<Override> = m0.overrides.iter().map(|o| o.parse().map_err(MirageError::User)).collect::<Result<_, _>>()?;
    let whole = load_graph(&m0.graph, &registry, &overrides, limits)?;
    if fingerprint(&whole) != m0.fingerprint {
        return Err(MirageError::User(format!("mirage merge: {} or a file it reads changed since the partials were rendered (fingerprint {} against {})", m0.graph.display(), fingerprint(&whole), m0.fingerprint)));
    }
    // Σ (sum − residual) in f64 per accumulation, rounded once to f32.
    let staging = tempfile_dir(out)?;
    let mut replaced = overrides.clone();
    for (node, _) in &m0.accumulations {
        let mut total: Option<(u32, u32, Vec<[f64; 4]>)> = None;
        for (dir, _) in &manifests {
            let sum = read_exr(&dir.join(format!("{node}.sum.exr")), limits)?;
            let residual = read_exr(&dir.join(format!("{node}.residual.exr")), limits)?;
            let (w, h) = sum.size();
            if residual.size() != (w, h) || total.as_ref().is_some_and(|t| (t.0, t.1) != (w, h)) {
                return Err(MirageError::User(format!("mirage merge: {}: `{node}`'s images differ in size from the other partials'", dir.display())));
            }
            let t = total.get_or_insert_with(|| (w, h, vec![[0.0; 4]; (w * h) as usize]));
            for ((t, s), r) in t.2.iter_mut().zip(sum.pixels()).zip(residual.pixels()) {
                for c in 0..4 {
                    t[c] += f64::from(s[c]) - f64::from(r[c]);
                }
            }
        }
        let (w, h, total) = total.expect("one partial at least");
        let merged = RgbaImage::from_pixels(w, h, total.iter().map(|p| p.map(|v| v as f32)).collect()).expect("sized");
        let file = staging.join(format!("{node}.merged.exr"));
        mirage_core::io::stage_image(&file, &merged, FileFormat::EXR, mirage_core::io::Content::Data).and_then(|s| s.commit()).map_err(|e| env(e.to_string()))?;
        // Read back as it is written, in the accumulation's output format.
        let format = whole.plan.step(node).map(|s| whole.plan.output_format(s, 0).name()).unwrap_or("Rgba32Float");
        replaced.push(Override { node: node.clone(), param: "path".into(), value: format!("{:?}", file.display().to_string()) });
        replaced.push(Override { node: node.clone(), param: "format".into(), value: format.to_string() });
    }
    let image_file = registry.specs.get("ImageFile").cloned().ok_or_else(|| MirageError::Internal("no ImageFile node kind".into()))?;
    let names: Vec<String> = m0.accumulations.iter().map(|(n, _)| n.clone()).collect();
    let loaded = load_graph_edited(&m0.graph, &registry, &replaced, limits, |doc| {
        for decl in doc.nodes.iter_mut().filter(|d| names.contains(&d.id)) {
            decl.spec = image_file.clone();
            decl.inputs.clear();
            decl.params = Default::default();
        }
        Ok(())
    })?;
    let images = backend.prepare(loaded.plan.clone())?.render(&mirage_core::SubframeContext::default())?;
    let written = crate::output::write_outputs(&loaded.plan, &images, out);
    let _ = std::fs::remove_dir_all(&staging);
    written
}

/// A fresh folder beside `out` for the merged images, removed after the merge.
fn tempfile_dir(out: &Path) -> Result<PathBuf, MirageError> {
    std::fs::create_dir_all(out).map_err(|e| env(format!("cannot create output directory `{}`: {e}", out.display())))?;
    let dir = out.join(format!(".mirage-{}-merge", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| env(format!("cannot create `{}`: {e}", dir.display())))?;
    Ok(dir)
}
