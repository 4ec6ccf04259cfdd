//! The parsers of the files the workbench reads, fuzzed by mutation (issue 20): each valid
//! file — the vehicle, the gains, the embedded scenarios, the campaign, the tuning targets,
//! a certificate, a campaign directory's `runs.csv` and `montecarlo.json` — is mutated (a number
//! replaced by an extreme value, a line deleted or repeated, characters inserted, the text cut
//! short) and parsed. A parser must never panic, and a mutation it accepts must pass the
//! same validation again (what was accepted is usable).
//!
//! CI runs [`DEFAULT_CASES`] cases per parser; `FUZZ_CASES=100000 cargo test --release -p
//! waverider --test it fuzz::` runs the long campaign.

use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use waverider_analysis::flight::LawChoice;
use waverider_analysis::montecarlo::{
    Campaign, CampaignDir, CampaignMeta, CampaignOutput, CampaignRequest,
};
use waverider_analysis::scenario::{Scenario, EMBEDDED_SCENARIOS};
use waverider_analysis::tune::Targets;
use waverider_analysis::verify::certify::{certify, check_certificate, BnbSettings, Certificate};
use waverider_analysis::verify::{RegionBox, RegionCenter, RegionProblem, RegionSettings};
use waverider_analysis::OperatingPoint;
use waverider_design::{Gains, LawKind, LeverMode};
use waverider_design::{GainsFile, DEFAULT_GAINS_TOML};
use waverider_model::{VehicleParams, DEFAULT_VEHICLE_TOML};

/// Cases per parser in the default run.
const DEFAULT_CASES: u32 = 200;

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// Values a number of a file is replaced with.
const EXTREMES: [&str; 12] = [
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-0.0",
    "1e-320",
    "18446744073709551616",
    "-1",
    "\"text\"",
    "[]",
];

/// One mutation of a text.
#[derive(Debug, Clone)]
enum Mutation {
    /// The k-th number (a run of digits) replaced by an extreme value.
    Number(usize, usize),
    /// Line k deleted.
    DeleteLine(usize),
    /// Line k repeated.
    RepeatLine(usize),
    /// A character inserted before the k-th character.
    Insert(usize, char),
    /// The text cut after a fraction of its characters (per mille).
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0..EXTREMES.len()).prop_map(|(k, v)| Mutation::Number(k, v)),
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::RepeatLine),
        (
            any::<usize>(),
            prop_oneof![
                Just('='),
                Just('['),
                Just(']'),
                Just('"'),
                Just('\n'),
                Just('#'),
                Just('.'),
                Just('-'),
                any::<char>()
            ]
        )
            .prop_map(|(k, c)| Mutation::Insert(k, c)),
        (0usize..1000).prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, m: &Mutation) -> String {
    match *m {
        Mutation::Number(k, v) => {
            // Runs of digits (with a sign, point and exponent) as (start, end) byte ranges.
            let b = text.as_bytes();
            let mut spans = Vec::new();
            let mut i = 0;
            while i < b.len() {
                if b[i].is_ascii_digit() {
                    let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
                    let mut j = i;
                    while j < b.len() && (b[j].is_ascii_digit() || b"._eE+-".contains(&b[j])) {
                        j += 1;
                    }
                    spans.push((start, j));
                    i = j;
                } else {
                    i += 1;
                }
            }
            if spans.is_empty() {
                return text.to_string();
            }
            let (s, e) = spans[k % spans.len()];
            format!("{}{}{}", &text[..s], EXTREMES[v], &text[e..])
        }
        Mutation::DeleteLine(k) | Mutation::RepeatLine(k) => {
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                return text.to_string();
            }
            let k = k % lines.len();
            let mut out: Vec<&str> = Vec::with_capacity(lines.len() + 1);
            for (i, l) in lines.iter().enumerate() {
                if i == k && matches!(m, Mutation::DeleteLine(_)) {
                    continue;
                }
                out.push(l);
                if i == k {
                    out.push(l);
                }
            }
            out.join("\n")
        }
        Mutation::Insert(k, c) => {
            let mut chars: Vec<char> = text.chars().collect();
            let k = k % (chars.len() + 1);
            chars.insert(k, c);
            chars.into_iter().collect()
        }
        Mutation::Truncate(per_mille) => {
            let chars: Vec<char> = text.chars().collect();
            chars[..chars.len() * per_mille / 1000].iter().collect()
        }
    }
}

fn mutated(base: &'static str) -> impl Strategy<Value = String> {
    prop::collection::vec(mutation(), 1..4)
        .prop_map(move |ms| ms.iter().fold(base.to_string(), |t, m| apply(&t, m)))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn a_mutated_vehicle_file_is_refused_or_valid(text in mutated(DEFAULT_VEHICLE_TOML)) {
        if let Ok(p) = VehicleParams::from_toml_str(&text, "fuzz") {
            prop_assert!(p.validate().is_ok(), "accepted but invalid: {text}");
        }
    }

    #[test]
    fn a_mutated_gains_file_is_refused_or_valid(text in mutated(DEFAULT_GAINS_TOML)) {
        if let Ok(g) = GainsFile::from_toml_str(&text, "fuzz") {
            prop_assert!(g.gains.validate().is_ok(), "accepted but invalid: {text}");
            prop_assert!(g.integral.validate().is_ok(), "accepted but invalid: {text}");
        }
    }

    #[test]
    fn a_mutated_scenario_is_refused_or_valid(
        k in 0..EMBEDDED_SCENARIOS.len(),
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let vehicle = VehicleParams::default_vehicle();
        let text = ms.iter().fold(EMBEDDED_SCENARIOS[k].1.to_string(), |t, m| apply(&t, m));
        if let Ok(s) = Scenario::from_toml_str(&text, "fuzz", &vehicle) {
            prop_assert!(s.validate(&vehicle).is_ok(), "accepted but invalid: {text}");
        }
    }

    #[test]
    fn a_mutated_campaign_is_refused_or_valid(ms in prop::collection::vec(mutation(), 1..4)) {
        let text = ms.iter().fold(Campaign::default_toml(), |t, m| apply(&t, m));
        if let Ok(c) = Campaign::from_toml_str(&text, "fuzz") {
            prop_assert!(c.validate().is_ok(), "accepted but invalid: {text}");
        }
    }

    #[test]
    fn mutated_tuning_targets_are_refused_or_valid(ms in prop::collection::vec(mutation(), 1..4)) {
        let text = ms.iter().fold(targets_toml(), |t, m| apply(&t, m));
        // Parsing checks the ranges; the names are checked against the law tuned (for the
        // paper's and the integral law: `validate`, against their variables).
        if let Ok(t) = Targets::from_toml_str(&text, "fuzz") {
            prop_assert!(t.validate_ranges().is_ok(), "accepted but invalid: {text}");
            let known = t
                .free
                .keys()
                .all(|n| waverider_analysis::tune::VARIABLES.contains(&n.as_str()));
            prop_assert_eq!(t.validate().is_ok(), known, "names: {}", text);
        }
    }

    #[test]
    fn a_mutated_certificate_is_refused_or_re_checks(ms in prop::collection::vec(mutation(), 1..4)) {
        let text = ms.iter().fold(certificate_json().to_string(), |t, m| apply(&t, m));
        if let Ok(c) = serde_json::from_str::<Certificate>(&text) {
            // Accepted: it re-checks (valid or not) or is refused with an error, never a
            // panic; written again it reads back the same.
            let _ = check_certificate(&VehicleParams::default_vehicle(), &c);
            let again: Certificate = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
            prop_assert_eq!(again.result.leaves.len(), c.result.leaves.len());
            prop_assert_eq!(again.result.tree, c.result.tree);
        }
    }

    #[test]
    fn a_campaign_directory_with_mutated_files_resumes_or_is_refused(
        file in 0..2usize,
        ms in prop::collection::vec(mutation(), 1..4),
    ) {
        let (dir, meta) = campaign_dir();
        let work = tempfile::tempdir().unwrap();
        for name in ["runs.csv", "montecarlo.json"] {
            std::fs::copy(dir.join(name), work.path().join(name)).unwrap();
        }
        let name = ["runs.csv", "montecarlo.json"][file];
        let path = work.path().join(name);
        let text = ms.iter().fold(std::fs::read_to_string(&path).unwrap(), |t, m| apply(&t, m));
        std::fs::write(&path, &text).unwrap();
        if let Ok(d) = CampaignDir::resume(work.path(), meta.clone()) {
            // Accepted: every run it holds is a run of this campaign, once, and the
            // runs.csv it appends to (rewritten from what it read) holds just those.
            d.runs_sink().unwrap().finish().unwrap();
            let kept = waverider_analysis::montecarlo::read_runs_csv(&work.path().join("runs.csv")).unwrap();
            prop_assert_eq!(kept.len(), d.done_count());
            let mut seen = std::collections::BTreeSet::new();
            for r in &kept {
                prop_assert!(r.index < meta.runs, "run {} of a {}-run campaign: {text}", r.index, meta.runs);
                prop_assert!(d.is_done(r.index));
                prop_assert!(seen.insert(r.index), "run {} twice: {text}", r.index);
            }
        }
    }
}

/// The tuning targets file: the default targets written out.
fn targets_toml() -> String {
    toml::to_string(&Targets::default()).expect("the targets serialise")
}

/// A small certificate (a budget of 300 boxes over the default box at 24 km, Mach 5), made
/// once.
fn certificate_json() -> &'static str {
    static TEXT: OnceLock<String> = OnceLock::new();
    TEXT.get_or_init(|| {
        let params = VehicleParams::default_vehicle();
        let spec = RegionProblem::new(
            OperatingPoint::new(&params, 24_000.0, 5.0, None),
            Gains::default(),
        )
        .with_settings(RegionSettings {
            half_widths: RegionBox {
                altitude_m: 12.0,
                speed_mps: 0.9,
                gamma_deg: 0.012,
                theta_deg: 0.012,
                q_deg_s: 0.03,
            },
            center: RegionCenter {
                altitude_m: 600.0,
                speed_mps: -30.0,
                gamma_deg: 0.8,
                theta_deg: 0.2,
                q_deg_s: -0.5,
            },
            ..RegionSettings::default()
        });
        let bnb = BnbSettings {
            c1: 0.0,
            c2: 1e9,
            max_boxes: 300,
            max_depth: 30,
            max_seconds: None,
        };
        let c = certify(&params, &spec, 0.0, &bnb).expect("the small certificate");
        serde_json::to_string_pretty(&c).unwrap()
    })
}

/// A finished campaign directory of 4 runs of the altitude step, made once.
fn campaign_dir() -> (&'static Path, &'static CampaignMeta) {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf, CampaignMeta)> = OnceLock::new();
    let (_, path, meta) = DIR.get_or_init(|| {
        let params = VehicleParams::default_vehicle();
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("mc");
        let request = CampaignRequest {
            params: &params,
            scenario_name: "altitude-step".into(),
            scenario: Scenario::load("altitude-step", &params).unwrap(),
            runs: 4,
            seed: 11,
            campaign: Campaign::default(),
            law: LawChoice::new(LawKind::Paper, &Default::default(), LeverMode::Reference).unwrap(),
            gains_source: None,
            law_flag: None,
            shard: None,
            threads: None,
            output: CampaignOutput::Create(&path),
        };
        let outcome = request.run(&|_, _| {}).expect("the campaign flies");
        (tmp, path, outcome.meta)
    });
    (path.as_path(), meta)
}

/// Found by the fuzzing of `runs.csv`: a line repeated (`RepeatLine` of the first run) was
/// taken as a second run, counted twice in the summary. Refused now, naming the line.
#[test]
fn a_runs_csv_with_a_repeated_line_is_refused_naming_it() {
    let (dir, meta) = campaign_dir();
    let work = tempfile::tempdir().unwrap();
    std::fs::copy(
        dir.join("montecarlo.json"),
        work.path().join("montecarlo.json"),
    )
    .unwrap();
    let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let repeated = [&lines[..2], &lines[1..]].concat().join("\n") + "\n";
    std::fs::write(work.path().join("runs.csv"), repeated).unwrap();
    let err = CampaignDir::resume(work.path(), meta.clone())
        .unwrap_err()
        .to_string();
    assert!(err.contains("line 3: run 0 appears twice"), "{err}");
    // A run of another campaign (its seed edited) is refused too.
    let edited = text.replacen(
        &format!("\n0,{},", lines[1].split(',').nth(1).unwrap()),
        "\n0,12345,",
        1,
    );
    std::fs::write(work.path().join("runs.csv"), edited).unwrap();
    let err = CampaignDir::resume(work.path(), meta.clone())
        .unwrap_err()
        .to_string();
    assert!(err.contains("run 0 has seed 12345"), "{err}");
}
