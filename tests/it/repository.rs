//! The repository as a fresh clone has it (issue 35).
//!
//! - No tracked file names the internal design pages that live outside the repository (the
//!   folder beside the checkout and the two pages of equations and numbers that used to be
//!   cited): a clone does not have them, and `docs/model.md`, `docs/control-law.md` and
//!   `docs/glossary.md` say what they said. The needles are built from parts, so that this
//!   file does not contain them.
//! - Every relative link of the Markdown pages (`README.md`, `docs/*.md`, every other
//!   tracked `.md`) points to a file that exists, and a `#fragment` into a Markdown page to
//!   one of its headings (GitHub's anchors).
//!
//! The files are those `git ls-files` lists; without git (a source archive) the directory is
//! walked instead, skipping `target/`, `.git/`, `.venv/` and `out/`.

use std::collections::HashSet;
use std::path::{Component, Path, PathBuf};
use std::process::Command;

/// The repository's root (this package is the workspace root).
fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What no file may contain: the internal folder as a path (`../` + it, or it alone) and the
/// two pages' file names.
fn needles() -> [&'static str; 3] {
    [
        concat!("shar", "ed/"),
        concat!("paper", "-model.md"),
        concat!("default-vehicle", ".md"),
    ]
}

/// The first needle found in `line`, if any.
fn forbidden_in(line: &str) -> Option<&'static str> {
    needles().into_iter().find(|n| line.contains(n))
}

/// The repository's files, relative to the root: tracked ones, or a walk without git.
fn repository_files() -> Vec<PathBuf> {
    let root = root();
    let listed = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(&root)
        .output();
    if let Ok(out) = listed {
        if out.status.success() && !out.stdout.is_empty() {
            return out
                .stdout
                .split(|&b| b == 0)
                .filter(|s| !s.is_empty())
                .map(|s| PathBuf::from(String::from_utf8_lossy(s).into_owned()))
                .collect();
        }
    }
    let mut files = Vec::new();
    walk(&root, &root, &mut files);
    files.sort();
    files
}

fn walk(root: &Path, dir: &Path, files: &mut Vec<PathBuf>) {
    const SKIP: [&str; 5] = ["target", ".git", ".venv", "out", "__pycache__"];
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let path = entry.path();
        let name = entry.file_name();
        if SKIP.iter().any(|s| name == *s) {
            continue;
        }
        if path.is_dir() {
            walk(root, &path, files);
        } else if let Ok(rel) = path.strip_prefix(root) {
            files.push(rel.to_path_buf());
        }
    }
}

/// The text of a file, or `None` for a binary file (a NUL byte in its first 8 KiB) or one
/// that cannot be read (listed by git but deleted in the working tree).
fn text_of(path: &Path) -> Option<String> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.iter().take(8192).any(|&b| b == 0) {
        return None;
    }
    Some(String::from_utf8_lossy(&bytes).into_owned())
}

#[test]
fn no_file_names_the_internal_design_pages() {
    let root = root();
    let files = repository_files();
    assert!(
        files.iter().any(|f| f == Path::new("Cargo.toml")),
        "the file list does not look like the repository: {} files",
        files.len()
    );
    let mut found = Vec::new();
    for rel in &files {
        let Some(text) = text_of(&root.join(rel)) else {
            continue;
        };
        for (i, line) in text.lines().enumerate() {
            if let Some(needle) = forbidden_in(line) {
                found.push(format!(
                    "{}:{}: names {needle:?}: {}",
                    rel.display(),
                    i + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} line(s) name pages a clone does not have; cite docs/model.md, docs/control-law.md \
         or docs/glossary.md instead:\n{}",
        found.len(),
        found.join("\n")
    );
}

#[test]
fn the_needles_are_found_where_they_are_and_not_in_this_file() {
    // The check itself: a planted reference is found, in either form, and this file, which
    // builds the needles from parts, holds none of them.
    let [folder, equations, numbers] = needles();
    assert_eq!(
        forbidden_in(&format!("see `../{folder}design/x`")),
        Some(folder)
    );
    assert_eq!(
        forbidden_in(&format!("({folder}design/{numbers})")),
        Some(folder)
    );
    assert_eq!(
        forbidden_in(&format!("// {equations}, (14)")),
        Some(equations)
    );
    assert_eq!(
        forbidden_in("docs/model.md §10, model/data/default-vehicle.toml"),
        None
    );
    let this = std::fs::read_to_string(root().join("tests/it/repository.rs")).unwrap();
    assert!(this.lines().all(|l| forbidden_in(l).is_none()));
}

/// GitHub's anchor of a heading's text: lower case; letters, digits, `-` and `_` kept,
/// spaces turned into `-`, everything else dropped.
fn slug(heading: &str) -> String {
    let mut out = String::new();
    for c in heading.trim().chars() {
        if c.is_alphanumeric() || c == '-' || c == '_' {
            out.extend(c.to_lowercase());
        } else if c == ' ' {
            out.push('-');
        }
    }
    out
}

/// Whether a line opens or closes a fenced code block.
fn is_fence(line: &str) -> bool {
    let t = line.trim_start();
    t.starts_with("```") || t.starts_with("~~~")
}

/// The anchors of a Markdown page: its ATX headings outside code blocks (`-1`, `-2`, … for
/// repeated ones, as GitHub numbers them) and explicit `id="…"` / `name="…"` attributes.
fn anchors(text: &str) -> HashSet<String> {
    let mut out = HashSet::new();
    let mut counts = std::collections::HashMap::<String, usize>::new();
    let mut fenced = false;
    for line in text.lines() {
        if is_fence(line) {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        for attr in ["id=\"", "name=\""] {
            let mut rest = line;
            while let Some(i) = rest.find(attr) {
                rest = &rest[i + attr.len()..];
                if let Some(end) = rest.find('"') {
                    out.insert(rest[..end].to_string());
                }
            }
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if (1..=6).contains(&hashes) && line[hashes..].starts_with(' ') {
            let title = line[hashes..].trim().trim_end_matches('#').trim_end();
            let base = slug(title);
            let n = counts.entry(base.clone()).or_insert(0);
            out.insert(if *n == 0 {
                base.clone()
            } else {
                format!("{base}-{n}")
            });
            *n += 1;
        }
    }
    out
}

/// The line without its inline code spans (text between backticks is not a link).
fn without_code_spans(line: &str) -> String {
    line.split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 0)
        .map(|(_, s)| s)
        .collect()
}

/// The link targets of a Markdown page with their line numbers: inline links and images
/// `[…](target)`, `![…](target)` and reference definitions `[label]: target`, outside code
/// blocks and code spans.
fn link_targets(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (i, raw) in text.lines().enumerate() {
        if is_fence(raw) {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        let line = without_code_spans(raw);
        let mut rest = line.as_str();
        while let Some(at) = rest.find("](") {
            rest = &rest[at + 2..];
            let rest_trimmed = rest.trim_start_matches('<');
            let end = rest_trimmed
                .find(|c: char| c == ')' || c == '>' || c.is_whitespace())
                .unwrap_or(rest_trimmed.len());
            out.push((i + 1, rest_trimmed[..end].to_string()));
        }
        if let Some(target) = reference_definition(&line) {
            out.push((i + 1, target.to_string()));
        }
    }
    out
}

/// The target of a reference definition `[label]: target` (optionally followed by a quoted
/// or parenthesised title and nothing else), so that prose such as `[0, 1]: the range` is
/// not taken for one.
fn reference_definition(line: &str) -> Option<&str> {
    let t = line.trim_start();
    if !t.starts_with('[') {
        return None;
    }
    let close = t.find("]:")?;
    if close < 2 || t[..close].contains(']') {
        return None;
    }
    let mut rest = t[close + 2..].split_whitespace();
    let target = rest.next()?;
    match rest.next() {
        None => Some(target),
        Some(title) if title.starts_with(['"', '\'', '(']) => Some(target),
        Some(_) => None,
    }
}

/// `%XX` escapes of a link target decoded (`%20` for a space).
fn percent_decoded(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// `base/rel` with `.` and `..` resolved lexically; `None` if it climbs out of the root.
fn resolve(base: &Path, rel: &str) -> Option<PathBuf> {
    let mut parts: Vec<Component> = base.components().collect();
    for c in Path::new(rel).components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                parts.pop()?;
            }
            other => parts.push(other),
        }
    }
    Some(parts.iter().collect())
}

/// What is wrong with one link target of the page `page` (relative to the root), if
/// anything. External links (`https:`, `mailto:` …) are not checked.
fn broken(root: &Path, page: &Path, target: &str) -> Option<String> {
    if target.is_empty() {
        return Some("an empty link target".into());
    }
    let scheme = target.find(':').map(|i| &target[..i]);
    if scheme.is_some_and(|s| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric())) {
        return None;
    }
    let (path, fragment) = match target.split_once('#') {
        Some((p, f)) => (p, Some(f)),
        None => (target, None),
    };
    let rel_target = if path.is_empty() {
        page.to_path_buf()
    } else {
        let dir = page.parent().unwrap_or(Path::new(""));
        match resolve(dir, &percent_decoded(path)) {
            Some(p) => p,
            None => return Some(format!("{target} leaves the repository")),
        }
    };
    let full = root.join(&rel_target);
    if !full.exists() {
        return Some(format!(
            "{target} points to {}, which does not exist",
            rel_target.display()
        ));
    }
    match fragment {
        Some(f) if !f.is_empty() && rel_target.extension().is_some_and(|e| e == "md") => {
            let text = std::fs::read_to_string(&full).ok()?;
            if anchors(&text).contains(&percent_decoded(f)) {
                None
            } else {
                Some(format!(
                    "{target}: {} has no heading with the anchor #{f}",
                    rel_target.display()
                ))
            }
        }
        _ => None,
    }
}

#[test]
fn every_relative_markdown_link_points_to_an_existing_file() {
    let root = root();
    let pages: Vec<PathBuf> = repository_files()
        .into_iter()
        .filter(|f| f.extension().is_some_and(|e| e == "md"))
        .collect();
    for required in [
        "README.md",
        "docs/model.md",
        "docs/control-law.md",
        "docs/glossary.md",
    ] {
        assert!(
            pages.iter().any(|p| p == Path::new(required)),
            "{required} is missing"
        );
    }
    let mut problems = Vec::new();
    let mut checked = 0;
    for page in &pages {
        let Some(text) = text_of(&root.join(page)) else {
            continue;
        };
        for (line, target) in link_targets(&text) {
            checked += 1;
            if let Some(why) = broken(&root, page, &target) {
                problems.push(format!("{}:{line}: {why}", page.display()));
            }
        }
    }
    assert!(
        checked > 20,
        "only {checked} links found: the parser is broken"
    );
    assert!(
        problems.is_empty(),
        "{} broken link(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_link_checker_reads_markdown_as_github_does() {
    // Anchors: punctuation dropped, spaces to hyphens, repeated headings numbered.
    assert_eq!(
        slug("6. Point D and its lever — (12)–(14)"),
        "6-point-d-and-its-lever--1214"
    );
    assert_eq!(slug("`waverider verify`"), "waverider-verify");
    assert_eq!(
        slug("1. Why the paper's law keeps an error"),
        "1-why-the-papers-law-keeps-an-error"
    );
    let a = anchors("# A\n```\n# not a heading\n```\n## A\n<a id=\"x\"></a>\n");
    assert!(a.contains("a") && a.contains("a-1") && a.contains("x"));
    assert!(!a.contains("not-a-heading"));
    // Links: inline and images, not inside code spans or blocks; reference definitions.
    let text = "See [m](model.md#2-x) and ![f](figures/f.png), not `[c](code.md)`.\n\
                ```\n[d](in-a-block.md)\n```\n[ref]: other.md \"title\"\n\
                [0, 1]: the range of the throttle\n";
    let targets: Vec<String> = link_targets(text).into_iter().map(|(_, t)| t).collect();
    assert_eq!(targets, ["model.md#2-x", "figures/f.png", "other.md"]);
    // Resolution is relative to the page, external links are skipped, a missing file and
    // a missing anchor are reported.
    let root = root();
    let page = Path::new("docs/control-law.md");
    assert_eq!(broken(&root, page, "model.md"), None);
    assert_eq!(broken(&root, page, "../README.md"), None);
    assert_eq!(broken(&root, page, "https://example.org/x"), None);
    assert!(broken(&root, page, "docs/model.md").is_some());
    assert!(broken(&root, page, "model.md#no-such-heading").is_some());
    assert_eq!(percent_decoded("a%20b"), "a b");
}
