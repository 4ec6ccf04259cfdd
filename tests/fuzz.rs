//! The parsers of the files the workbench reads, fuzzed by mutation (issue 20): each valid
//! file — the vehicle, the gains, the embedded scenarios, the campaign — is mutated (a number
//! replaced by an extreme value, a line deleted or repeated, characters inserted, the text cut
//! short) and parsed. A parser must never panic, and a mutation it accepts must pass the
//! same validation again (what was accepted is usable).
//!
//! CI runs [`DEFAULT_CASES`] cases per parser; `FUZZ_CASES=100000 cargo test --release --test
//! fuzz` runs the long campaign.

use proptest::prelude::*;
use waverider_analysis::montecarlo::Campaign;
use waverider_analysis::scenario::{Scenario, EMBEDDED_SCENARIOS};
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
}
