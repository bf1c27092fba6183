//! The speed-against-accuracy report as a person sees it: `mirage bench --report` writes the
//! charts, their data and the examples, and the page loads in headless Chromium with every image
//! and no error (Chromium is installed by `cargo xtask test` where missing: a missing browser
//! fails this test, never skips it).

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

#[test]
fn the_report_opens_in_a_browser_with_every_image_and_no_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let o = Command::new(env!("CARGO_BIN_EXE_mirage"))
        .args(["bench", "--report", out.to_str().unwrap(), "--only", "fog", "--only", "accum-patterns", "--only", "oit-depth"])
        .current_dir(root())
        .output()
        .expect("the binary runs");
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
    // The data: each chart with its series, and the examples rendered.
    let json: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    let names: Vec<&str> = json["charts"].as_array().unwrap().iter().map(|c| c["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["fog", "accum-patterns", "oit-depth"]);
    // Each chart as SVG and as PNG (the same chart drawn twice: a real image, not a blank one),
    // with its note on what theory predicts.
    for chart in json["charts"].as_array().unwrap() {
        let name = chart["name"].as_str().unwrap();
        assert!(std::fs::read_to_string(out.join(format!("{name}.svg"))).unwrap().contains("<svg"), "{name}.svg");
        let png = mirage_core::io::load_data_within(&out.join(format!("{name}.png")), 1 << 20).unwrap_or_else(|e| panic!("{name}.png: {e}"));
        assert_eq!(png.size(), (720, 440), "{name}.png");
        let white = png.pixels().iter().filter(|p| p[..3] == [1.0, 1.0, 1.0]).count();
        assert!(white > png.pixels().len() / 2 && white < png.pixels().len() * 99 / 100, "{name}.png: {white} white pixels: a chart on white");
        assert!(chart["note"].as_str().unwrap().len() > 40, "{name} has a note");
    }
    let patterns = &json["charts"][1]["series"];
    assert!(patterns.as_array().unwrap().iter().any(|s| s["name"] == "Sobol" && s["points"].as_array().unwrap().len() == 5), "{patterns}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("accum-patterns,Grid,256,")), "{csv}");
    let examples = json["examples"].as_array().unwrap();
    assert!(examples.len() >= 20, "{} examples rendered", examples.len());
    let images: usize = examples.iter().map(|e| e["images"].as_array().unwrap().len()).sum();
    // Each example's plan as a picture, with its outputs named.
    for e in examples {
        let picture = std::fs::read_to_string(out.join(e["plan_picture"].as_str().unwrap())).unwrap();
        assert!(picture.contains("<svg"), "{}", e["graph"]);
        for image in e["images"].as_array().unwrap() {
            let output = Path::new(image.as_str().unwrap()).file_stem().unwrap().to_str().unwrap();
            assert!(picture.contains(&format!(">{output}<")), "{}: the plan picture names output {output}", e["graph"]);
        }
    }
    // Each plan's memory: aliasing never needs more than every resource apart, nor less than
    // the lower bound.
    for e in examples {
        let m = &e["memory"];
        let (naive, aliased, lower) = (m["naive"].as_u64().unwrap(), m["aliased"].as_u64().unwrap(), m["lower_bound"].as_u64().unwrap());
        assert!(lower <= aliased && aliased <= naive && naive > 0, "{}: {m}", e["graph"]);
    }
    // The browser: every <img> loaded (charts, pictures, examples), no error on the page.
    let page = format!("file://{}", out.join("index.html").display());
    let browser = Command::new("chromium")
        .args(["--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", &page])
        .output()
        .expect("chromium runs (`cargo xtask test` installs it where it is missing)");
    assert!(browser.status.success(), "{}", String::from_utf8_lossy(&browser.stderr));
    let dom = String::from_utf8_lossy(&browser.stdout);
    let status = dom.split("<p id=\"report-status\"").nth(1).and_then(|s| s.split('>').next()).unwrap_or_else(|| panic!("no status in the page: {dom}"));
    let expected = 3 + images + examples.len();
    assert!(status.contains(&format!("data-images-ok=\"{expected}\"")), "{status} ({expected} images expected: charts, outputs, plans)");
    assert!(status.contains("data-images-failed=\"0\"") && status.contains("data-errors=\"0\""), "{status}");
    // A broken image is seen as one: remove a chart and look again.
    std::fs::remove_file(out.join("fog.svg")).unwrap();
    let dom = Command::new("chromium").args(["--headless", "--no-sandbox", "--disable-gpu", "--dump-dom", &page]).output().unwrap();
    assert!(String::from_utf8_lossy(&dom.stdout).contains("data-images-failed=\"1\""));
}
