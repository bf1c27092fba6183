//! Headless graph tests: a RON file holds a graph (inline or by path) and expectations.
//!
//! ```ron
//! GraphTest(
//!     graph: "../../graphs/checker.ron",   // or an inline Graph(...)
//!     expect: [
//!         Parity(max_rmse: 1e-4),                                   // CPU against GPU
//!         Golden(output: "beauty", file: "golden/checker.exr", max_rmse: 1e-4),
//!         Pixel(output: "beauty", at: (0, 0), value: (1, 1, 1, 1), tolerance: 1e-6),
//!     ],
//! )
//! ```
//! `Match(a: "x", b: "y", max_rmse: 1e-6)` holds two outputs of the graph to each other.
//! A bad graph expects its error instead: `Error(contains: "unknown node kind", at: (4, 16))`;
//! an error that only a backend finds must come from every backend.
//! A plain `Graph(...)` file is run as a parity test with the default bound, or the one a
//! comment line in it states: `// parity: 1e-3 (why)`.

use crate::backend::Backends;
use crate::load::finish;
use crate::{MirageError, load_graph};
use mirage_core::io::{FileFormat, write_image};
use mirage_core::color::{Alpha, Transfer};
use mirage_core::metrics::{compare, difference_image};
use mirage_core::{RgbaImage, SubframeContext};
use mirage_graph::document::{DocumentSeed, parse_with};
use mirage_core::inputs::DEFAULT_INPUTS;
use mirage_graph::{Diagnostics, Limits, Plan, SourceMap};
use serde::Deserialize;
use serde::de::{self, DeserializeSeed, IgnoredAny, MapAccess, Visitor};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// CPU against GPU, in linear light, for graphs with no stated bound.
pub const DEFAULT_PARITY_RMSE: f64 = 1e-4;

#[derive(Clone, Debug, Deserialize, PartialEq)]
pub enum Expectation {
    /// CPU and GPU outputs agree (all outputs when `output` is not given).
    Parity {
        #[serde(default)]
        output: Option<String>,
        max_rmse: f64,
    },
    /// Both backends match a golden EXR beside the test file.
    Golden { output: String, file: String, max_rmse: f64 },
    /// One pixel on both backends.
    Pixel { output: String, at: (u32, u32), value: (f32, f32, f32, f32), tolerance: f32 },
    /// Two outputs of the graph agree, on each backend (two techniques for one result).
    Match { a: String, b: String, max_rmse: f64 },
    /// The graph is rejected with this error (at this line and column of its file).
    Error {
        contains: String,
        #[serde(default)]
        at: Option<(usize, usize)>,
    },
}

/// The outcome of one test file.
#[derive(Debug, Default)]
pub struct TestOutcome {
    pub name: String,
    pub failures: Vec<String>,
    /// Goldens written by `--bless`, and other things worth saying.
    pub notes: Vec<String>,
    /// What each expectation measured against its bound, pass or fail (to set bounds from).
    pub measured: Vec<String>,
}

impl TestOutcome {
    pub fn passed(&self) -> bool {
        self.failures.is_empty()
    }
}

/// Directories that hold what graphs refer to, not graphs.
const NOT_GRAPHS: [&str; 4] = ["golden", "inputs", "scenes", "assets"];

/// Files a path stands for: a `.ron` file, or every `.ron` graph or graph test below a
/// directory (sorted), leaving out scene files and the directories in `NOT_GRAPHS`.
pub fn collect_test_files(path: &Path) -> Vec<PathBuf> {
    if path.is_dir() {
        let mut out = Vec::new();
        let mut entries: Vec<PathBuf> = std::fs::read_dir(path).into_iter().flatten().flatten().map(|e| e.path()).collect();
        entries.sort();
        for e in entries {
            if e.is_dir() {
                if e.file_name().and_then(|n| n.to_str()).is_some_and(|n| !NOT_GRAPHS.contains(&n)) {
                    out.extend(collect_test_files(&e));
                }
            } else if e.extension().is_some_and(|x| x == "ron")
                && std::fs::read_to_string(&e).map_or(true, |t| first_identifier(&t) != Some("Scene"))
            {
                out.push(e);
            }
        }
        out
    } else {
        vec![path.to_path_buf()]
    }
}

/// A test file parsed: its plan (or why it did not load) and what it expects.
struct LoadedTest {
    plan: Result<Arc<Plan>, LoadFailure>,
    expect: Vec<Expectation>,
}

/// Reads and loads a test file (a `GraphTest(...)` or a plain graph); `Err` when the file itself
/// is unreadable or no valid test.
fn load_test(path: &Path, registry: &crate::Registry) -> Result<LoadedTest, String> {
    let text = mirage_graph::read_source(path).map_err(|e| format!("test file: {e}"))?;
    let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut sources = SourceMap::default();
    let id = sources.add(path.display().to_string(), text, Some(path));

    let is_test = first_identifier(sources.text(id)) == Some("GraphTest");
    let (graph, expect) = if is_test {
        parse_with(TestSeed { graph: None }, id, &sources).map_err(|d| format!("invalid test file:\n{}", Diagnostics::from(d).render(&sources)))?
    } else {
        let bound = stated_parity(sources.text(id)).unwrap_or(DEFAULT_PARITY_RMSE);
        (GraphRef::Inline, vec![Expectation::Parity { output: None, max_rmse: bound }])
    };

    let plan = match &graph {
        GraphRef::File(p) => load_graph(&dir.join(p), registry, &[], &Limits::default()).map(|l| l.plan).map_err(LoadFailure::Other),
        GraphRef::Inline => {
            let parsed = if is_test {
                parse_with(TestSeed { graph: Some(DocumentSeed::new(&registry.specs, id, sources.text(id), &dir, &DEFAULT_INPUTS)) }, id, &sources).map(|(g, _)| match g {
                    GraphRef::Parsed(doc) => Ok(*doc),
                    _ => Err(()),
                })
            } else {
                parse_with(DocumentSeed::new(&registry.specs, id, sources.text(id), &dir, &DEFAULT_INPUTS), id, &sources).map(Ok)
            };
            match parsed {
                Err(d) => Err(LoadFailure::Located(d.into(), std::mem::take(&mut sources))),
                Ok(Err(())) => Err(LoadFailure::Other(MirageError::Internal("inline graph not parsed".into()))),
                Ok(Ok(doc)) => finish(doc, &mut sources, &dir, registry, &[], &Limits::default()).map(|(_, plan)| plan).map_err(LoadFailure::Other),
            }
        }
        GraphRef::Parsed(_) => unreachable!("only the second pass parses the graph"),
    };
    Ok(LoadedTest { plan, expect })
}

/// Whether the file at `path` is a graph test (`GraphTest(...)`) rather than a graph.
pub fn is_graph_test(path: &Path) -> bool {
    mirage_graph::read_source(path).is_ok_and(|text| first_identifier(&text) == Some("GraphTest"))
}

/// A graph test's graph checked as `mirage check` checks a graph: its plan, or the graph's own
/// errors, located in the file that holds it (a test of a bad graph gives the error it expects).
pub fn check_test(path: &Path, registry: &crate::Registry) -> Result<Arc<Plan>, MirageError> {
    let test = load_test(path, registry).map_err(MirageError::User)?;
    test.plan.map_err(|failure| match failure {
        LoadFailure::Located(d, sources) => MirageError::from_diagnostics(&d, &sources),
        LoadFailure::Other(e) => e,
    })
}

/// The plan of a test file that loads and expects no error (a plain graph or a `GraphTest`), for
/// tests that run every graph some other way.
pub fn test_plan(path: &Path, registry: &crate::Registry) -> Option<Arc<Plan>> {
    let test = load_test(path, registry).ok()?;
    let expects_error = test.expect.iter().any(|e| matches!(e, Expectation::Error { .. }));
    test.plan.ok().filter(|_| !expects_error)
}

/// Every example graph (`graphs/` under `root`) and graph test (`tests/graphs/`) that loads and
/// expects no error, with its plan; without the 1080p peer scenes unless `peer`.
pub fn example_plans(root: &Path, registry: &crate::Registry, peer: bool) -> Vec<(PathBuf, Arc<Plan>)> {
    collect_test_files(&root.join("graphs"))
        .into_iter()
        .chain(collect_test_files(&root.join("tests/graphs")))
        .filter(|file| peer || !file.components().any(|c| c.as_os_str() == "peer"))
        .filter_map(|file| test_plan(&file, registry).map(|plan| (file, plan)))
        .collect()
}

/// Runs one test file (a `GraphTest(...)` or a plain graph) on both backends.
/// A graph that names WGSL nodes (`plugins: [...]`) runs on backends of its own that know them.
pub fn run_test_file(path: &Path, backends: &mut Backends, bless: bool) -> TestOutcome {
    match crate::registry_for(path, backends.registry(), &[], &Limits::default()) {
        Err(e) => TestOutcome { name: path.display().to_string(), failures: vec![e.to_string()], ..Default::default() },
        Ok(extended) if extended.specs.kinds().count() != backends.registry().specs.kinds().count() => run_with(path, &mut Backends::new(extended), bless),
        Ok(_) => run_with(path, backends, bless),
    }
}

/// [`run_test_file`] with backends that know every kind the file uses.
fn run_with(path: &Path, backends: &mut Backends, bless: bool) -> TestOutcome {
    let mut outcome = TestOutcome { name: path.display().to_string(), ..Default::default() };
    let registry = backends.registry().clone();
    let (loaded, expect) = match load_test(path, &registry) {
        Ok(test) => (test.plan, test.expect),
        Err(e) => {
            outcome.failures.push(e);
            return outcome;
        }
    };

    let expected_error = expect.iter().find_map(|e| match e {
        Expectation::Error { contains, at } => Some((contains.clone(), *at)),
        _ => None,
    });
    let plan = match (loaded, &expected_error) {
        (Ok(plan), _) => plan,
        (Err(failure), Some((contains, at))) => {
            check_error(&failure.describe(), failure.location(), contains, *at, &mut outcome);
            return outcome;
        }
        (Err(failure), None) => {
            outcome.failures.push(failure.describe());
            return outcome;
        }
    };

    // Run on both backends; a missing GPU adapter is a failure, never a skip. An expected error
    // must come from every backend: a graph that one backend runs fails the expectation (the
    // backends would disagree on what the graph means).
    let mut results: Vec<(&str, Vec<(String, RgbaImage)>)> = Vec::new();
    for name in ["cpu", "gpu"] {
        let run = (|| {
            let backend = if name == "cpu" { backends.cpu()? } else { backends.gpu()? };
            backend.prepare(plan.clone())?.run(&SubframeContext::default(), |_, _| {})
        })();
        match (run, &expected_error) {
            (Ok(images), None) => results.push((name, images)),
            (Ok(_), Some((contains, _))) => {
                outcome.failures.push(format!("expected an error containing `{contains}` from every backend, but the graph ran on {name}"))
            }
            (Err(e), Some((contains, at))) => {
                let before = outcome.failures.len();
                check_error(&e.to_string(), None, contains, *at, &mut outcome);
                for f in &mut outcome.failures[before..] {
                    *f = format!("{name}: {f}");
                }
            }
            (Err(e), None) => outcome.failures.push(format!("{name}: {e}")),
        }
    }
    if expected_error.is_some() {
        return outcome;
    }
    if results.len() < 2 {
        return outcome;
    }
    for e in &expect {
        check(e, &results, path.parent().unwrap_or(Path::new("")), bless, &mut outcome);
    }
    outcome
}

enum GraphRef {
    File(String),
    Inline,
    Parsed(Box<mirage_graph::Document>),
}

enum LoadFailure {
    Located(Diagnostics, SourceMap),
    Other(MirageError),
}

impl LoadFailure {
    fn describe(&self) -> String {
        match self {
            LoadFailure::Located(d, s) => d.render(s),
            LoadFailure::Other(e) => e.to_string(),
        }
    }
    fn location(&self) -> Option<(usize, usize)> {
        match self {
            LoadFailure::Located(d, s) => d.0.iter().find_map(|d| d.line_col(s)),
            LoadFailure::Other(e) => location_in_message(&e.to_string()),
        }
    }
}

/// The `line:col` of the first `file:line:col:` in a rendered message.
fn location_in_message(message: &str) -> Option<(usize, usize)> {
    message.lines().find_map(|line| {
        let mut parts = line.split(':').skip(1);
        let l = parts.next()?.trim().parse().ok()?;
        let c = parts.next()?.trim().parse().ok()?;
        Some((l, c))
    })
}

fn check_error(message: &str, location: Option<(usize, usize)>, contains: &str, at: Option<(usize, usize)>, outcome: &mut TestOutcome) {
    if !message.contains(contains) {
        outcome.failures.push(format!("expected an error containing `{contains}`, got:\n{message}"));
    }
    if let Some(at) = at
        && location != Some(at)
    {
        outcome.failures.push(format!("expected the error at {}:{}, got {location:?}:\n{message}", at.0, at.1));
    }
}

fn image_of<'a>(images: &'a [(String, RgbaImage)], name: &str) -> Option<&'a RgbaImage> {
    images.iter().find(|(n, _)| n == name).map(|(_, i)| i)
}

fn check(e: &Expectation, results: &[(&str, Vec<(String, RgbaImage)>)], dir: &Path, bless: bool, outcome: &mut TestOutcome) {
    let (cpu, gpu) = (&results[0].1, &results[1].1);
    match e {
        Expectation::Parity { output, max_rmse } => {
            for (name, a) in cpu {
                if output.as_ref().is_some_and(|o| o != name) {
                    continue;
                }
                let Some(b) = image_of(gpu, name) else { continue };
                if let Some(m) = compare(a, b) {
                    outcome.measured.push(format!("parity `{name}`: RMSE {:.2e}, max abs {:.2e} (bound RMSE {max_rmse:.1e})", m.rmse, m.max_abs));
                }
                match compare(a, b) {
                    Some(m) if m.rmse <= *max_rmse && m.non_finite == 0 => {}
                    Some(m) => outcome.failures.push(format!(
                        "parity of `{name}`: CPU vs GPU RMSE {:.3e} (bound {max_rmse:.1e}), max abs {:.3e}, {} non-finite pixels",
                        m.rmse, m.max_abs, m.non_finite
                    )),
                    None => outcome.failures.push(format!("parity of `{name}`: sizes differ")),
                }
            }
            if let Some(o) = output
                && image_of(cpu, o).is_none()
            {
                outcome.failures.push(format!("the graph has no output `{o}`"));
            }
        }
        Expectation::Golden { output, file, max_rmse } => {
            let golden_path = dir.join(file);
            let Some(reference) = image_of(cpu, output) else {
                outcome.failures.push(format!("the graph has no output `{output}`"));
                return;
            };
            let golden = mirage_core::io::load_image(&golden_path).ok();
            let matches = |img: &RgbaImage, g: &RgbaImage| compare(img, g).is_some_and(|m| m.rmse <= *max_rmse && m.non_finite == 0);
            if bless && golden.as_ref().is_none_or(|g| !matches(reference, g)) {
                let written = golden_path
                    .parent()
                    .map(std::fs::create_dir_all)
                    .transpose()
                    .map_err(|e| e.to_string())
                    .and_then(|_| write_image(&golden_path, reference, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).map_err(|e| e.to_string()));
                match written {
                    Ok(()) => outcome.notes.push(format!("blessed {}", golden_path.display())),
                    Err(e) => outcome.failures.push(format!("cannot bless {}: {e}", golden_path.display())),
                }
                return;
            }
            let Some(golden) = golden else {
                outcome.failures.push(format!("golden {} is missing or unreadable (run `mirage test --bless` to write it)", golden_path.display()));
                return;
            };
            for (backend, images) in results {
                let Some(img) = image_of(images, output) else { continue };
                let m = compare(img, &golden);
                if let Some(m) = m {
                    outcome.measured.push(format!("{backend}: golden `{output}`: RMSE {:.2e}, max abs {:.2e} (bound RMSE {max_rmse:.1e})", m.rmse, m.max_abs));
                }
                if m.is_some_and(|m| m.rmse <= *max_rmse && m.non_finite == 0) {
                    continue;
                }
                let stem = golden_path.with_extension("");
                let actual = PathBuf::from(format!("{}.{backend}.actual.exr", stem.display()));
                let diff = PathBuf::from(format!("{}.{backend}.diff.png", stem.display()));
                // Name only the files really written (no difference image of two sizes).
                let mut wrote = Vec::new();
                if write_image(&actual, img, FileFormat::EXR, Transfer::Linear, Alpha::Premultiplied).is_ok() {
                    wrote.push(actual.display().to_string());
                }
                if let Some(d) = difference_image(img, &golden)
                    && write_image(&diff, &d, FileFormat::Png8, Transfer::Srgb, Alpha::Straight).is_ok()
                {
                    wrote.push(diff.display().to_string());
                }
                let what = match m {
                    Some(m) => format!("RMSE {:.3e} (bound {max_rmse:.1e}), max abs {:.3e}", m.rmse, m.max_abs),
                    None => format!("sizes differ: {}×{} against the golden's {}×{}", img.width(), img.height(), golden.width(), golden.height()),
                };
                let wrote = if wrote.is_empty() { "wrote nothing".to_string() } else { format!("wrote {}", wrote.join(" and ")) };
                outcome.failures.push(format!("{backend}: `{output}` against {}: {what}; {wrote}", golden_path.display()));
            }
        }
        Expectation::Pixel { output, at, value, tolerance } => {
            let want = [value.0, value.1, value.2, value.3];
            for (backend, images) in results {
                let Some(img) = image_of(images, output) else {
                    outcome.failures.push(format!("the graph has no output `{output}`"));
                    return;
                };
                if let Some(got) = img.get(at.0, at.1) {
                    let e = got.iter().zip(want).map(|(g, w)| (g - w).abs()).fold(0.0, f32::max);
                    outcome.measured.push(format!("{backend}: pixel `{output}` {at:?}: max abs {e:.2e} (tolerance {tolerance:.1e})"));
                }
                match img.get(at.0, at.1) {
                    Some(got) if got.iter().zip(want).all(|(g, w)| (g - w).abs() <= *tolerance) => {}
                    Some(got) => outcome.failures.push(format!("{backend}: `{output}` at {at:?} is {got:?}, expected {want:?} ± {tolerance}")),
                    None => outcome.failures.push(format!("{backend}: {at:?} is outside `{output}` ({}×{})", img.width(), img.height())),
                }
            }
        }
        Expectation::Match { a, b, max_rmse } => {
            for (backend, images) in results {
                match (image_of(images, a), image_of(images, b)) {
                    (Some(x), Some(y)) => match compare(x, y).inspect(|m| {
                        outcome.measured.push(format!("{backend}: match `{a}` `{b}`: RMSE {:.2e}, max abs {:.2e} (bound RMSE {max_rmse:.1e})", m.rmse, m.max_abs))
                    }) {
                        Some(m) if m.rmse <= *max_rmse && m.non_finite == 0 => {}
                        Some(m) => outcome.failures.push(format!("{backend}: `{a}` against `{b}`: RMSE {:.3e} (bound {max_rmse:.1e}), max abs {:.3e}", m.rmse, m.max_abs)),
                        None => outcome.failures.push(format!("{backend}: `{a}` and `{b}` differ in size")),
                    },
                    _ => outcome.failures.push(format!("the graph lacks output `{a}` or `{b}`")),
                }
            }
        }
        Expectation::Error { .. } => {}
    }
}

/// A plain graph's own parity bound, from a comment line `// parity: 1e-3 (why)`.
fn stated_parity(text: &str) -> Option<f64> {
    text.lines().find_map(|l| l.trim().strip_prefix("// parity:")?.split_whitespace().next()?.parse().ok())
}

/// The first identifier after whitespace and comments: `GraphTest` or `Graph`.
fn first_identifier(text: &str) -> Option<&str> {
    let mut rest = text;
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.split_once('\n').map_or("", |(_, r)| r);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.split_once("*/").map_or("", |(_, r)| r);
        } else {
            break;
        }
    }
    let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
    (end > 0).then(|| &rest[..end])
}

/// Reads a `GraphTest(...)`. Without a graph seed it collects the expectations and skips an
/// inline graph; with one it parses the inline graph (whose errors are the graph's errors).
struct TestSeed<'a> {
    graph: Option<DocumentSeed<'a>>,
}

impl<'de> DeserializeSeed<'de> for TestSeed<'_> {
    type Value = (GraphRef, Vec<Expectation>);
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
        d.deserialize_struct("GraphTest", &["graph", "expect"], self)
    }
}

impl<'de> Visitor<'de> for TestSeed<'_> {
    type Value = (GraphRef, Vec<Expectation>);
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("GraphTest(graph: \"file.ron\" or Graph(...), expect: [...])")
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let (mut graph, mut expect) = (None, Vec::new());
        while let Some(key) = map.next_key::<String>()? {
            match key.as_str() {
                "graph" => graph = Some(map.next_value_seed(GraphFieldSeed { graph: self.graph })?),
                "expect" if self.graph.is_none() => expect = map.next_value()?,
                "expect" => {
                    map.next_value::<IgnoredAny>()?;
                }
                other => return Err(de::Error::custom(format!("unknown GraphTest field `{other}` (expected `graph`, `expect`)"))),
            }
        }
        let graph = graph.ok_or_else(|| de::Error::custom("GraphTest needs `graph`"))?;
        if expect.is_empty() && self.graph.is_none() {
            return Err(de::Error::custom("GraphTest needs at least one expectation in `expect`"));
        }
        Ok((graph, expect))
    }
}

struct GraphFieldSeed<'a> {
    graph: Option<DocumentSeed<'a>>,
}

impl<'de> DeserializeSeed<'de> for GraphFieldSeed<'_> {
    type Value = GraphRef;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<GraphRef, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for GraphFieldSeed<'_> {
    type Value = GraphRef;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a graph file path or an inline Graph(...)")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<GraphRef, E> {
        Ok(GraphRef::File(v.to_string()))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<GraphRef, A::Error> {
        match self.graph {
            Some(seed) => Ok(GraphRef::Parsed(Box::new(seed.visit_map(map)?))),
            None => {
                while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
                Ok(GraphRef::Inline)
            }
        }
    }
}
