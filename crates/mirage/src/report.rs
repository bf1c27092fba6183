//! The speed-against-accuracy report (`mirage bench --report DIR`): every chart's SVG, its
//! series as JSON and CSV, the example graphs rendered, and an HTML page that shows them all,
//! readable offline (every file it names lies beside it).

use crate::MirageError;
use crate::chart::Series;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What one chart drew.
pub struct Drawn {
    /// The `mirage chart` name; the SVG is `NAME.svg`.
    pub name: &'static str,
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Pictures written beside the chart.
    pub pictures: Vec<PathBuf>,
    /// What theory predicts and what the chart shows ([`chart_notes`](crate::chart_notes)).
    pub note: &'static str,
}

/// The peer benchmark's tables as `cargo xtask peer` last wrote them, and where from.
pub struct Peer {
    pub source: String,
    pub text: String,
}

/// A rendered example: the graph file and the PNG files its outputs were written to (relative
/// to the report's folder).
pub struct Rendered {
    pub graph: String,
    pub images: Vec<String>,
    /// The plan's picture (SVG, relative to the report's folder).
    pub plan_picture: String,
    /// The plan's memory report: every resource apart, the aliased slots, the lower bound (bytes).
    pub memory: [u64; 3],
    /// Steps, and those of them in fused passes.
    pub steps: (usize, usize),
}

/// Writes `results.json`, `results.csv` and `index.html` into `dir`, beside the charts.
pub fn write(dir: &Path, charts: &[Drawn], rendered: &[Rendered], peer: Option<&Peer>, machine: &str) -> Result<(), MirageError> {
    let json = serde_json::json!({
        "machine": machine,
        "charts": charts.iter().map(|c| serde_json::json!({
            "name": c.name,
            "title": c.title,
            "x": c.x_label,
            "y": c.y_label,
            "svg": format!("{}.svg", c.name),
            "png": format!("{}.png", c.name),
            "note": c.note,
            "series": c.series.iter().map(|s| serde_json::json!({ "name": s.name, "points": s.points })).collect::<Vec<_>>(),
        })).collect::<Vec<_>>(),
        "examples": rendered.iter().map(|r| serde_json::json!({
            "graph": r.graph,
            "images": r.images,
            "plan_picture": r.plan_picture,
            "memory": { "naive": r.memory[0], "aliased": r.memory[1], "lower_bound": r.memory[2] },
            "steps": r.steps.0,
            "fused_steps": r.steps.1,
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&json).map_err(|e| MirageError::Internal(e.to_string()))?;
    write_file(&dir.join("results.json"), &text)?;
    let mut csv = String::from("chart,series,x,y\n");
    for c in charts {
        for s in &c.series {
            for (x, y) in &s.points {
                let _ = writeln!(csv, "{},{},{x},{y}", c.name, quoted(&s.name));
            }
        }
    }
    write_file(&dir.join("results.csv"), &csv)?;
    write_file(&dir.join("index.html"), &html(dir, charts, rendered, peer, machine))
}

/// A CSV field, quoted where it needs to be.
fn quoted(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn html(dir: &Path, charts: &[Drawn], rendered: &[Rendered], peer: Option<&Peer>, machine: &str) -> String {
    let mut h = String::from(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>mirage: speed against accuracy</title>\n<style>\nbody { font-family: sans-serif; max-width: 1100px; margin: 2em auto; color: #222; }\nimg.chart { width: 100%; max-width: 900px; border: 1px solid #ddd; }\n.gallery { display: flex; flex-wrap: wrap; gap: 12px; }\n.gallery figure { margin: 0; }\n.gallery img { max-width: 256px; image-rendering: pixelated; border: 1px solid #ddd; }\nimg.plan { max-width: 100%; max-height: 320px; }\np.note { max-width: 900px; font-size: 0.9em; color: #333; }\npre { font-size: 0.75em; overflow-x: auto; }\ntable { border-collapse: collapse; font-size: 0.85em; }\ntd, th { border: 1px solid #ccc; padding: 2px 6px; text-align: right; }\ncode { background: #f4f4f4; }\n</style>\n</head>\n<body>\n<h1>mirage: speed against accuracy</h1>\n",
    );
    let _ = writeln!(h, "<p>{}. Every chart: <code>mirage chart NAME</code>; this page: <code>mirage bench --report {}</code>. Data: <a href=\"results.json\">results.json</a>, <a href=\"results.csv\">results.csv</a>.</p>", escape(machine), escape(&dir.display().to_string()));
    h.push_str("<h2>Charts</h2>\n");
    for c in charts {
        let _ = writeln!(h, "<section id=\"{0}\">\n<h3>{1}</h3>\n<p><code>mirage chart {0}</code> (<a href=\"{0}.svg\">SVG</a>, <a href=\"{0}.png\">PNG</a>)</p>\n<img class=\"chart\" src=\"{0}.svg\" alt=\"{1}\">", c.name, escape(&c.title));
        if !c.note.is_empty() {
            let _ = writeln!(h, "<p class=\"note\">{}</p>", escape(c.note));
        }
        for p in &c.pictures {
            let file = p.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
            let _ = writeln!(h, "<img src=\"{0}\" alt=\"{0}\">", escape(&file));
        }
        let xs: Vec<f64> = {
            let mut xs: Vec<f64> = c.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)).collect();
            xs.sort_by(f64::total_cmp);
            xs.dedup();
            xs
        };
        if !c.series.is_empty() && xs.len() <= 12 {
            let _ = write!(h, "<details><summary>data ({} against {})</summary>\n<table><tr><th>{}</th>", escape(&c.y_label), escape(&c.x_label), escape(&c.x_label));
            for x in &xs {
                let _ = write!(h, "<th>{x}</th>");
            }
            h.push_str("</tr>\n");
            for s in &c.series {
                let _ = write!(h, "<tr><th>{}</th>", escape(&s.name));
                for x in &xs {
                    match s.points.iter().find(|p| p.0 == *x) {
                        Some(p) => {
                            let _ = write!(h, "<td>{:.3e}</td>", p.1);
                        }
                        None => h.push_str("<td></td>"),
                    }
                }
                h.push_str("</tr>\n");
            }
            h.push_str("</table></details>\n");
        }
        h.push_str("</section>\n");
    }
    h.push_str("<h2>The framework's own figures</h2>\n<p>Memory of every example's plan (every resource apart, the aliased slots, the lower bound no plan can beat: the most bytes alive at one step) and its steps, fused ones among them.</p>\n<table><tr><th>graph</th><th>naive</th><th>aliased</th><th>lower bound</th><th>steps</th><th>fused</th></tr>\n");
    let mib = |b: u64| format!("{:.2} MiB", b as f64 / f64::from(1u32 << 20));
    for r in rendered {
        let _ = writeln!(h, "<tr><th>{}</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>", escape(&r.graph), mib(r.memory[0]), mib(r.memory[1]), mib(r.memory[2]), r.steps.0, r.steps.1);
    }
    h.push_str("</table>\n");
    match peer {
        Some(p) => {
            let _ = writeln!(h, "<h3>The peer benchmark</h3>\n<p>Fixed-function OpenGL (Mesa through OSMesa) beside mirage on both backends, from the last <code>cargo xtask peer</code> ({}; not re-run here: it needs OSMesa and a C compiler).</p>\n<pre>{}</pre>", escape(&p.source), escape(&p.text));
        }
        None => h.push_str("<h3>The peer benchmark</h3>\n<p>Not run: <code>cargo xtask peer</code> writes <code>target/peer/peer.md</code>, which this page then shows.</p>\n"),
    }
    h.push_str("<h2>Examples</h2>\n<p>Each example's outputs and its plan (<code>mirage plan GRAPH --svg</code>: culled nodes dashed, steps that vary per subframe shaded, fused steps outlined in blue).</p>\n");
    for r in rendered {
        let _ = writeln!(h, "<section class=\"example\">\n<h3><code>{}</code></h3>\n<div class=\"gallery\">", escape(&r.graph));
        for image in &r.images {
            let _ = writeln!(h, "<figure><img src=\"{0}\" alt=\"{0}\"><figcaption><code>{0}</code></figcaption></figure>", escape(image));
        }
        let _ = writeln!(h, "</div>\n<img class=\"plan\" src=\"{0}\" alt=\"plan of {1}\">\n</section>", escape(&r.plan_picture), escape(&r.graph));
    }
    h.push_str(STATUS_SCRIPT);
    h.push_str("</body>\n</html>\n");
    h
}

/// Once the page has loaded, says in `#report-status` how many images loaded, how many did not
/// and how many errors the page raised: what a browser test reads back (`--dump-dom`).
const STATUS_SCRIPT: &str = r#"<p id="report-status">loading</p>
<script>
let errors = 0;
window.addEventListener("error", () => { errors += 1; }, true);
window.addEventListener("load", () => {
  const images = Array.from(document.images);
  const ok = images.filter((i) => i.complete && i.naturalWidth > 0).length;
  const status = document.getElementById("report-status");
  status.dataset.imagesOk = ok;
  status.dataset.imagesFailed = images.length - ok;
  status.dataset.errors = errors;
  status.textContent = `${ok} of ${images.length} images loaded, ${errors} errors`;
});
</script>
"#;

/// Writes a whole file or nothing (a temporary file renamed).
pub fn write_file(path: &Path, text: &str) -> Result<(), MirageError> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| MirageError::Environment(format!("cannot write {}: {e}", path.display())))
}
