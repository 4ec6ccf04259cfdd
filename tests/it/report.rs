//! `waverider report`: the page has every section, every table's data file, every figure
//! embedded (and decodable), and — in headless Chromium — every image displayed at its size.
//!
//! The browser check needs Debian's `chromium` (installed by `.ci/run`). Where no browser
//! exists it says so on stderr and is skipped, except when `WAVERIDER_REQUIRE_BROWSER` is
//! set (CI sets it), where a missing browser fails the test.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn waverider(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_waverider"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The section anchors of the page, in order.
const SECTIONS: [&str; 8] = [
    "overview",
    "schedule",
    "manifold",
    "flights",
    "verification",
    "regions",
    "tuning",
    "campaign",
];

/// The `data:image/png;base64,` payloads of `html` (decoded by the `base64` crate's
/// decoder) with their `width`/`height` and `data-file` attributes.
fn embedded_images(html: &str) -> Vec<(Vec<u8>, u32, u32, String)> {
    use base64::Engine as _;
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find("<img ") {
        let tag_end = rest[i..].find('>').unwrap() + i;
        let tag = &rest[i..tag_end];
        let attr = |name: &str| -> String {
            let k = format!("{name}=\"");
            let s = tag
                .find(&k)
                .unwrap_or_else(|| panic!("{name} in {}", &tag[..60]))
                + k.len();
            tag[s..s + tag[s..].find('"').unwrap()].to_string()
        };
        let src = attr("src");
        let b64 = src
            .strip_prefix("data:image/png;base64,")
            .unwrap_or_else(|| {
                panic!(
                    "an image that is not embedded: {}",
                    &src[..src.len().min(80)]
                )
            });
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .expect("valid base64");
        out.push((
            bytes,
            attr("width").parse().unwrap(),
            attr("height").parse().unwrap(),
            attr("data-file"),
        ));
        rest = &rest[tag_end..];
    }
    out
}

fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("WAVERIDER_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    for name in ["chromium", "chromium-browser", "google-chrome"] {
        for dir in std::env::var("PATH").unwrap_or_default().split(':') {
            let p = Path::new(dir).join(name);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

/// Loads a copy of `html` in headless Chromium with a probe script that lists, after the
/// load event, every image's `complete`, natural and displayed size; returns that list.
fn images_in_browser(browser: &Path, html: &str, dir: &Path) -> Vec<[f64; 5]> {
    let probe = r#"<script>
window.addEventListener('load', () => {
  const rows = Array.from(document.images).map(i => {
    const r = i.getBoundingClientRect();
    return [i.complete ? 1 : 0, i.naturalWidth, i.naturalHeight, r.width, r.height];
  });
  const pre = document.createElement('pre');
  pre.id = 'image-probe';
  pre.textContent = JSON.stringify(rows);
  document.body.appendChild(pre);
});
</script></body>"#;
    let page = dir.join("probe.html");
    std::fs::write(&page, html.replacen("</body>", probe, 1)).unwrap();
    let profile = tempfile::tempdir().unwrap();
    let out = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--window-size=1200,900",
            "--virtual-time-budget=20000",
            "--dump-dom",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium starts");
    let dom = String::from_utf8_lossy(&out.stdout);
    let start = dom.find("<pre id=\"image-probe\">").unwrap_or_else(|| {
        panic!(
            "the probe did not run (browser stderr: {})",
            String::from_utf8_lossy(&out.stderr)
        )
    }) + "<pre id=\"image-probe\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    serde_json::from_str(&dom[start..end]).unwrap()
}

#[test]
fn the_quick_report_has_every_section_and_every_image_displays() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let o = waverider(&[
        "report",
        "--quick",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let index: Value = serde_json::from_slice(&o.stdout).unwrap();
    // The index lists what was written, and it is all there.
    let files = index["files"].as_array().unwrap();
    assert!(files.len() > 50, "{} files", files.len());
    for f in files {
        let p = out.join(f.as_str().unwrap());
        assert!(p.is_file(), "{} listed but missing", p.display());
    }
    assert_eq!(index["findings"]["flights"], 9);
    assert_eq!(index["findings"]["flights_completed"], 9);
    assert_eq!(index["findings"]["flights_unexplained"], 0);

    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let mut last = 0;
    for id in SECTIONS {
        let at = html
            .find(&format!("<h2 id=\"{id}\">"))
            .unwrap_or_else(|| panic!("section {id} missing"));
        assert!(at > last, "section {id} out of order");
        last = at;
    }
    for needle in [
        "Trim and linearisation along the schedule",
        "Trim manifold",
        "paper-cruise",
        "altitude-step",
        "unhealthy-launch",
        "paper-low-torque",
        "paper-high-torque",
        "Verification along the flights",
        "Region checks along the schedule",
        "Active constraints",
        "Given versus tuned gains",
        "Campaign summary",
        // (Needles without an apostrophe: the page escapes it.)
        "the integral law and a gain-scheduled LQR beside the",
        "Lyapunov decrease along the flights: the lqr law",
    ] {
        assert!(html.contains(needle), "report.html lacks {needle:?}");
        assert!(md.contains(needle), "report.md lacks {needle:?}");
    }
    // The LQR's column is the LQR's flight: the cruise's last segment (30 km, Mach 8, where
    // its throttle saturates) as `simulate --law lqr` flies it on its own.
    let row = md
        .lines()
        .find(|l| l.starts_with("| paper-cruise | nominal | 5000 |"))
        .expect("the cruise's last segment in the tracking table");
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    let o = waverider(&[
        "simulate",
        "--scenario",
        "paper-cruise",
        "--law",
        "lqr",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let sim: Value = serde_json::from_slice(&o.stdout).unwrap();
    let last = &sim["segments"][4];
    let h = last["final_altitude_error_m"].as_f64().unwrap();
    let m = last["final_mach_error"].as_f64().unwrap();
    assert_eq!(
        (cells[10], cells[11]),
        (format!("{h:.1}").as_str(), format!("{m:.4}").as_str()),
        "{row}"
    );
    // Self-contained: no reference to anything outside the page.
    for bad in [
        "src=\"http",
        "href=\"http",
        "<link",
        "<script",
        "src=\"file",
    ] {
        assert!(!html.contains(bad), "report.html references {bad}");
    }
    // Every table's data file exists and has the table's rows.
    let tables = html.matches("<table>").count();
    let data: Vec<&str> = md.matches("Data: [").collect();
    assert_eq!(data.len(), tables, "one data file per table");
    for line in md.lines().filter(|l| l.starts_with("Data: [")) {
        let path = &line["Data: [".len()..line.find(']').unwrap()];
        let text = std::fs::read_to_string(out.join(path)).unwrap();
        assert!(text.lines().count() >= 2, "{path} has no rows");
    }
    // Every figure is embedded, decodes as a PNG, and its size attributes are its own.
    let images = embedded_images(&html);
    let md_figures = md.matches("![").count();
    assert_eq!(
        images.len(),
        md_figures,
        "every figure of report.md is in the page"
    );
    assert!(images.len() >= 30, "{} figures", images.len());
    for (bytes, w, h, file) in &images {
        let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
            .expect("an embedded PNG decodes");
        assert_eq!((img.width(), img.height()), (*w, *h));
        assert!(*w >= 400 && *h >= 200, "{w}×{h}");
        // What the page embeds is the file it names, byte for byte.
        let on_disk = std::fs::read(out.join(file)).unwrap();
        assert!(
            on_disk == *bytes,
            "{file}: the embedded image is not the file"
        );
    }

    // In a browser: every image loaded, at its natural size, and displayed.
    let Some(browser) = chromium() else {
        if std::env::var_os("WAVERIDER_REQUIRE_BROWSER").is_some() {
            panic!("WAVERIDER_REQUIRE_BROWSER is set but no chromium was found");
        }
        eprintln!(
            "SKIPPED: the browser check of report.html (no chromium on PATH; \
             `apt-get install chromium`, or set WAVERIDER_CHROMIUM)"
        );
        return;
    };
    let shown = images_in_browser(&browser, &html, dir.path());
    assert_eq!(shown.len(), images.len(), "images the browser sees");
    for (i, (row, (_, w, h, _))) in shown.iter().zip(&images).enumerate() {
        let [complete, nw, nh, dw, dh] = *row;
        assert_eq!(complete, 1.0, "image {i} not loaded");
        assert_eq!((nw, nh), (*w as f64, *h as f64), "image {i}: natural size");
        assert!(dw > 100.0 && dh > 50.0, "image {i} displayed at {dw}×{dh}");
        // Scaled to the column, never distorted.
        assert!(
            ((dw / dh) - (nw / nh)).abs() < 0.02 * (nw / nh),
            "image {i}: aspect {dw}×{dh} vs {nw}×{nh}"
        );
    }
}

#[test]
fn bad_report_requests_exit_2_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("never");
    let o = out.to_str().unwrap();
    let missing = dir.path().join("missing.toml");
    for (args, needle) in [
        (vec!["report", "--out", o, "--runs", "0"], "runs"),
        (vec!["report", "--out", o, "--threads", "0"], "threads"),
        (
            vec!["report", "--out", o, "--gains", missing.to_str().unwrap()],
            "missing.toml",
        ),
    ] {
        let r = waverider(&args);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
