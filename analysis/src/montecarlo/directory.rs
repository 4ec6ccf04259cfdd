//! A campaign directory: what identifies the campaign (`montecarlo.json`), its runs as they
//! finish (`runs.csv`, appended line by line so that an interrupted campaign keeps every
//! finished run), and its results (the summary, the replay files of the worst runs).
//!
//! ```text
//! CampaignDir::create(dir, meta)        a new campaign (montecarlo.json written); refused
//!                                       where one is (CampaignDir::replace starts it anew)
//! CampaignDir::resume(dir, meta)        the same campaign continued: its finished runs kept
//! dir.is_done(index)                    the directory has run `index` already
//! dir.runs_sink()?  → sink.append(&run) runs.csv rewritten whole, then appended as runs finish
//! dir.write_results(&problem)           runs.csv in index order, summary, replays
//! merge_campaigns(&shards, out)         the shards' runs, checked to be one campaign
//! ```
//!
//! Nothing here holds the runs in memory: a directory knows which runs it has by one bit
//! per run of the campaign, and `runs.csv` is read and rewritten line by line
//! ([`super::runs_file`]), so a campaign of 10⁶ runs resumes and summarises in the memory
//! of one of 10³.

use super::runs_csv_line;
use super::runs_file::{write_runs_with, write_sorted, RunsCsv};
use super::statistics::{campaign_statistics, CampaignStatistics, HISTOGRAM_BINS};
use super::{Campaign, CampaignProblem, RunResult};
use crate::error::AnalysisError;
use crate::flight::LawDesign;
use crate::output::{write_atomic, write_json};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use waverider_model::MassStatePlant;

/// What identifies a campaign, checked on resume and merge (`montecarlo.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignMeta {
    /// The scenario as given (embedded name or file).
    pub scenario: String,
    /// Runs of the whole campaign.
    pub runs: usize,
    /// The campaign seed.
    pub seed: u64,
    /// What is drawn and what counts as a success.
    pub campaign: Campaign,
    /// The gains file, if not the defaults.
    pub gains: Option<String>,
    /// The law, when chosen on the command line over the gains file's (`--law`); left out
    /// of montecarlo.json otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<waverider_design::LawKind>,
}

/// A campaign directory, created or resumed, locked while this value lives.
#[derive(Debug)]
pub struct CampaignDir {
    path: PathBuf,
    meta: CampaignMeta,
    done: RunSet,
    _lock: CampaignLock,
}

/// A set of run indices below a campaign's runs: one bit per run.
#[derive(Debug, Clone, Default)]
struct RunSet {
    bits: Vec<u64>,
    count: usize,
}

impl RunSet {
    fn new(runs: usize) -> Self {
        RunSet {
            bits: vec![0; runs.div_ceil(64)],
            count: 0,
        }
    }
    fn contains(&self, i: usize) -> bool {
        self.bits
            .get(i / 64)
            .is_some_and(|w| w >> (i % 64) & 1 == 1)
    }
    /// Adds `i` (below the runs); `false` if it was there.
    fn insert(&mut self, i: usize) -> bool {
        let fresh = !self.contains(i);
        if fresh {
            self.bits[i / 64] |= 1 << (i % 64);
            self.count += 1;
        }
        fresh
    }
}

/// The name of a campaign directory's lock file.
pub const LOCK_FILE: &str = ".waverider.lock";

/// The lock of a campaign directory while a run writes to it: the file [`LOCK_FILE`],
/// created exclusively with the holder's process id and start time, removed when the lock is
/// dropped. A second run on the same directory is refused, naming the holder, and touches
/// nothing. A lock left by a process that no longer runs (killed: no drop) is taken over
/// where that can be told (`/proc/<pid>` on Linux); elsewhere the message says to remove it.
#[derive(Debug)]
pub struct CampaignLock {
    path: PathBuf,
}

impl CampaignLock {
    /// Locks the existing directory `dir`.
    pub fn acquire(dir: &Path) -> Result<CampaignLock, AnalysisError> {
        let path = dir.join(LOCK_FILE);
        let mut taken_over = false;
        loop {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    // Held from here: a failed write below drops (removes) it.
                    let lock = CampaignLock { path };
                    let since = std::time::SystemTime::now()
                        .duration_since(std::time::UNIX_EPOCH)
                        .map_or(0, |d| d.as_secs());
                    writeln!(f, "pid {} since {since} (unix time)", std::process::id())
                        .map_err(|e| io(&lock.path, e))?;
                    return Ok(lock);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    let holder = holder.trim();
                    if !taken_over && holder_is_gone(holder) {
                        // Left by a run that was killed: take it over.
                        let _ = std::fs::remove_file(&path);
                        taken_over = true;
                        continue;
                    }
                    return Err(io(
                        &path,
                        std::io::Error::new(
                            std::io::ErrorKind::AlreadyExists,
                            format!(
                                "the campaign directory {} is being written by another run ({holder}); wait for it \
                                 to end, or remove the lock if that process is gone",
                                dir.display()
                            ),
                        ),
                    ));
                }
                Err(e) => return Err(io(&path, e)),
            }
        }
    }
}

/// The holder `pid N …` of a lock no longer runs (Linux: no `/proc/N`); `false` where that
/// cannot be told.
fn holder_is_gone(holder: &str) -> bool {
    let pid = holder
        .strip_prefix("pid ")
        .and_then(|r| r.split_whitespace().next())
        .and_then(|p| p.parse::<u32>().ok());
    match pid {
        Some(pid) if Path::new("/proc/self").exists() => {
            !Path::new(&format!("/proc/{pid}")).exists()
        }
        _ => false,
    }
}

impl Drop for CampaignLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// What [`CampaignDir::write_results`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignResults {
    /// The summary of the runs and the histograms of the figures.
    pub statistics: CampaignStatistics,
    /// The `simulate` command that replays each worst run exactly.
    pub replay: Vec<String>,
    /// The files written (runs.csv, the replay files, summary.json).
    pub files: Vec<PathBuf>,
}

fn io(path: &Path, source: std::io::Error) -> AnalysisError {
    AnalysisError::Io {
        path: path.display().to_string(),
        source,
    }
}

impl CampaignDir {
    /// The campaign `meta` in a new directory `path` (created if missing): `montecarlo.json`
    /// written, no finished runs. A directory that already holds a campaign
    /// (`montecarlo.json`) is refused, untouched: continue it with [`CampaignDir::resume`],
    /// or start it anew with [`CampaignDir::replace`].
    pub fn create(path: &Path, meta: CampaignMeta) -> Result<CampaignDir, AnalysisError> {
        CampaignDir::start(path, meta, false)
    }

    /// The campaign `meta` in `path`, started anew: a campaign there is replaced (its
    /// `runs.csv`, summary, replay files and figures removed).
    pub fn replace(path: &Path, meta: CampaignMeta) -> Result<CampaignDir, AnalysisError> {
        CampaignDir::start(path, meta, true)
    }

    fn start(path: &Path, meta: CampaignMeta, replace: bool) -> Result<CampaignDir, AnalysisError> {
        std::fs::create_dir_all(path).map_err(|e| io(path, e))?;
        let lock = CampaignLock::acquire(path)?;
        if path.join("montecarlo.json").exists() {
            if !replace {
                return Err(AnalysisError::invalid_text(
                    "--out",
                    path.display().to_string(),
                    "holds a campaign (montecarlo.json): continue it with --resume, or start it anew with --force",
                ));
            }
            remove_results(path)?;
        }
        write_json(&meta, &path.join("montecarlo.json"))?;
        Ok(CampaignDir {
            path: path.to_path_buf(),
            done: RunSet::new(meta.runs),
            meta,
            _lock: lock,
        })
    }

    /// The campaign in `path` continued: its `montecarlo.json` must be `meta` (the same
    /// scenario, runs, seed, campaign and gains), and its finished runs are kept (a line
    /// cut off by an interruption is dropped). `runs.csv` is read line by line, each run
    /// checked to be one of this campaign's, once.
    pub fn resume(path: &Path, meta: CampaignMeta) -> Result<CampaignDir, AnalysisError> {
        let old = CampaignDir::read_meta(path)?;
        if old != meta {
            return Err(AnalysisError::invalid_text(
                "--resume",
                path.display().to_string(),
                format!(
                    "the campaign there differs (it has scenario {}, {} runs, seed {}): resume with the same settings",
                    old.scenario, old.runs, old.seed
                ),
            ));
        }
        let lock = CampaignLock::acquire(path)?;
        let done = runs_of(&RunsCsv::new(path.join("runs.csv")), &meta)?;
        write_json(&meta, &path.join("montecarlo.json"))?;
        Ok(CampaignDir {
            path: path.to_path_buf(),
            meta,
            done,
            _lock: lock,
        })
    }

    /// The `montecarlo.json` of the campaign directory `path`.
    pub fn read_meta(path: &Path) -> Result<CampaignMeta, AnalysisError> {
        let p = path.join("montecarlo.json");
        let text = waverider_model::input::read_text(&p, waverider_model::input::MAX_CONFIG_BYTES)
            .map_err(|_| {
                AnalysisError::invalid_text(
                    "campaign directory",
                    path.display().to_string(),
                    "is not a campaign directory (no montecarlo.json)",
                )
            })?;
        let meta: CampaignMeta = serde_json::from_str(&text).map_err(|e| {
            AnalysisError::invalid_text(
                "campaign file",
                p.display().to_string(),
                format!("cannot be read: {e}"),
            )
        })?;
        crate::montecarlo::check_runs(i64::try_from(meta.runs).unwrap_or(i64::MAX))?;
        Ok(meta)
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// What identifies the campaign.
    pub fn meta(&self) -> &CampaignMeta {
        &self.meta
    }

    /// The number of runs finished before (0 for a new campaign).
    pub fn done_count(&self) -> usize {
        self.done.count
    }

    /// The directory holds run `index` already.
    pub fn is_done(&self, index: usize) -> bool {
        self.done.contains(index)
    }

    /// `runs.csv` for streaming: rewritten whole with the finished runs, line by line (a
    /// resumed file may end in a line cut off by the interruption), then opened for
    /// appending.
    pub fn runs_sink(&self) -> Result<RunsSink, AnalysisError> {
        let path = self.path.join("runs.csv");
        let source = RunsCsv::new(&path);
        write_runs_with(&path, |put| source.scan(&mut |_, r| put(&r)).map(|_| ()))?;
        RunsSink::append_to(&path)
    }

    /// Writes the results of the runs in `runs.csv` (all of the campaign's runs so far),
    /// flown by `problem` (the campaign of this directory: same seed and draws):
    /// `runs.csv` whole in index order, a replay file per worst run (a scenario file with
    /// the run's perturbed start — as `problem`'s plant trims it — and its error factors as a
    /// case, replayed exactly by `waverider simulate --scenario FILE --case run-I`), and
    /// `summary.json`. The statistics are computed from the file in a few passes, not from
    /// the runs in memory.
    pub fn write_results<P: MassStatePlant, L: LawDesign>(
        &self,
        problem: &CampaignProblem<'_, P, L>,
    ) -> Result<CampaignResults, AnalysisError> {
        let meta = &self.meta;
        if problem.seed != meta.seed || *problem.campaign != meta.campaign {
            return Err(AnalysisError::invalid_text(
                "campaign directory",
                self.path.display().to_string(),
                "results are written for the campaign the directory holds (same seed and draws)",
            ));
        }
        let runs_csv = RunsCsv::new(self.path.join("runs.csv"));
        write_sorted(std::slice::from_ref(&runs_csv), runs_csv.path())?;
        crate::interrupt::check()?;
        let statistics = campaign_statistics(&runs_csv, HISTOGRAM_BINS)?;
        let mut files = vec![runs_csv.path().to_path_buf()];
        let mut replay = Vec::new();
        let gains_flag = meta
            .gains
            .as_ref()
            .map_or(String::new(), |g| format!(" --gains {g}"))
            + &meta
                .law
                .map_or(String::new(), |l| format!(" --law {}", l.name()));
        for r in &statistics.summary.worst {
            let (mut sc, case, _, _) = problem.run_setup(r.index)?;
            let name = format!("run-{}", r.index);
            sc.cases = BTreeMap::from([(name.clone(), case)]);
            let path = self.path.join(format!("replay-{}.toml", r.index));
            let scenario_toml = toml::to_string(&sc)
                .map_err(|e| AnalysisError::refused("replay scenario", e.to_string()))?;
            let text = format!(
                "# Replays run {} of the campaign (seed {}) exactly:\n#   waverider simulate --scenario {} --case {name}{gains_flag}\n{scenario_toml}",
                r.index,
                meta.seed,
                path.display(),
            );
            write_atomic(&path, text.as_bytes())?;
            replay.push(format!(
                "waverider simulate --scenario {} --case {name}{gains_flag}",
                path.display()
            ));
            files.push(path);
        }
        let s = self.path.join("summary.json");
        write_json(&statistics.summary, &s)?;
        files.push(s);
        Ok(CampaignResults {
            statistics,
            replay,
            files,
        })
    }
}

/// Removes what a campaign wrote in `dir` besides `montecarlo.json` (replaced next): its
/// runs, summary, replay files and figures.
fn remove_results(dir: &Path) -> Result<(), AnalysisError> {
    let entries = std::fs::read_dir(dir).map_err(|e| io(dir, e))?;
    for entry in entries {
        let entry = entry.map_err(|e| io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let ours = name == "runs.csv"
            || name == "summary.json"
            || (name.starts_with("replay-") && name.ends_with(".toml"))
            || (name.starts_with("montecarlo_")
                && [".png", ".svg", ".csv"].iter().any(|x| name.ends_with(x)));
        if ours && entry.path().is_file() {
            std::fs::remove_file(entry.path()).map_err(|e| io(&entry.path(), e))?;
        }
    }
    Ok(())
}

/// The runs `file` holds, checked to be runs of the campaign `meta`, each once: an index
/// below the campaign's runs, the seed [`super::run_seed`] gives it, no index twice (a line
/// repeated or edited by hand would be counted twice or as another run). Read line by line;
/// an error names the line.
fn runs_of(file: &RunsCsv, meta: &CampaignMeta) -> Result<RunSet, AnalysisError> {
    let mut seen = RunSet::new(meta.runs);
    file.scan(&mut |line, r| {
        let bad = |why: String| {
            AnalysisError::invalid_text(
                "runs.csv",
                file.path().display().to_string(),
                format!("line {line}: {why}"),
            )
        };
        if r.index >= meta.runs {
            return Err(bad(format!(
                "run {} is not a run of this {}-run campaign",
                r.index, meta.runs
            )));
        }
        let seed = super::run_seed(meta.seed, r.index);
        if r.seed != seed {
            return Err(bad(format!(
                "run {} has seed {}, not the campaign's {seed} for it",
                r.index, r.seed
            )));
        }
        if !seen.insert(r.index) {
            return Err(bad(format!("run {} appears twice", r.index)));
        }
        Ok(())
    })?;
    Ok(seen)
}

/// `runs.csv` open for appending: one line per finished run, flushed at once. Safe to share
/// between worker threads; the first write error is kept for [`RunsSink::finish`].
#[derive(Debug)]
pub struct RunsSink {
    path: PathBuf,
    file: Mutex<std::fs::File>,
    error: Mutex<Option<std::io::Error>>,
}

impl RunsSink {
    /// The existing file `path`, opened for appending.
    pub fn append_to(path: &Path) -> Result<RunsSink, AnalysisError> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| io(path, e))?;
        Ok(RunsSink {
            path: path.to_path_buf(),
            file: Mutex::new(file),
            error: Mutex::new(None),
        })
    }

    /// Appends the line of `r`.
    pub fn append(&self, r: &RunResult) {
        let line = match runs_csv_line(r) {
            Ok(l) => l,
            Err(e) => {
                let mut err = self.error.lock().expect("not poisoned");
                err.get_or_insert(std::io::Error::other(e.to_string()));
                return;
            }
        };
        let mut f = self.file.lock().expect("not poisoned");
        if let Err(e) = f.write_all(line.as_bytes()).and_then(|_| f.flush()) {
            self.error.lock().expect("not poisoned").get_or_insert(e);
        }
    }

    /// The first write error, if any.
    pub fn finish(self) -> Result<(), AnalysisError> {
        match self.error.into_inner().expect("not poisoned") {
            Some(e) => Err(io(&self.path, e)),
            None => Ok(()),
        }
    }
}

/// The shard directories `dirs`, checked to be one campaign (the same `montecarlo.json`)
/// and each to hold runs of it, merged by index (a run held twice is taken once) into the
/// new campaign directory `out` (replacing a campaign there with `replace`): its
/// `montecarlo.json` and its `runs.csv` in index order, written line by line. Results are
/// written next with [`CampaignDir::write_results`].
pub fn merge_campaigns(
    dirs: &[PathBuf],
    out: &Path,
    replace: bool,
) -> Result<CampaignDir, AnalysisError> {
    let first = dirs
        .first()
        .ok_or_else(|| AnalysisError::refused("--merge", "needs at least one directory"))?;
    let meta = CampaignDir::read_meta(first)?;
    let mut sources = Vec::new();
    for d in dirs {
        let m = CampaignDir::read_meta(d)?;
        if m != meta {
            return Err(AnalysisError::invalid_text(
                "--merge",
                d.display().to_string(),
                format!(
                    "another campaign (scenario {}, {} runs, seed {}) than {}",
                    m.scenario,
                    m.runs,
                    m.seed,
                    first.display()
                ),
            ));
        }
        let runs_csv = RunsCsv::new(d.join("runs.csv"));
        runs_of(&runs_csv, &meta)?;
        sources.push(runs_csv);
    }
    let same = |a: &Path, b: &Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if dirs.iter().any(|d| same(d, out)) {
        return Err(AnalysisError::invalid_text(
            "--out",
            out.display().to_string(),
            "is one of the shards merged: merge into another directory",
        ));
    }
    let mut dir = CampaignDir::start(out, meta, replace)?;
    let merged = RunsCsv::new(out.join("runs.csv"));
    write_sorted(&sources, merged.path())?;
    dir.done = runs_of(&merged, &dir.meta)?;
    Ok(dir)
}

/// `I/N` of `--shard` (1 ≤ I ≤ N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), AnalysisError> {
    let parts: Vec<&str> = s.split('/').collect();
    let parsed = match parts.as_slice() {
        [i, n] => i.parse::<usize>().ok().zip(n.parse::<usize>().ok()),
        _ => None,
    };
    match parsed {
        Some((i, n)) if n >= 1 && (1..=n).contains(&i) => Ok((i, n)),
        _ => Err(AnalysisError::invalid_text(
            "shard",
            s,
            "must be I/N with 1 ≤ I ≤ N",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::super::{read_runs_csv, runs_csv_header};
    use super::*;
    use crate::scenario::Scenario;
    use waverider_model::VehicleParams;

    fn meta(runs: usize) -> CampaignMeta {
        CampaignMeta {
            scenario: "unhealthy-launch".into(),
            runs,
            seed: 7,
            campaign: Campaign::default(),
            gains: None,
            law: None,
        }
    }

    #[test]
    fn a_resumed_directory_keeps_its_whole_runs_and_refuses_another_campaign() {
        // Two runs flown, the file then cut in the middle of a third line (an interruption):
        // resuming keeps the two whole runs, has the rest to do, and refuses other settings.
        let p = VehicleParams::default_vehicle();
        let sc = Scenario::load("unhealthy-launch", &p).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let dir = CampaignDir::create(tmp.path(), meta(4)).unwrap();
        let campaign = dir.meta().campaign;
        let sink = dir.runs_sink().unwrap();
        let plant = waverider_model::TruthVehicle::new(&p, sc.start.mass_kg).unwrap();
        let problem = super::super::CampaignProblem {
            params: &p,
            plant: &plant,
            law: &crate::flight::PaperLaw::new(waverider_design::Gains::default()),
            scenario: &sc,
            campaign: &campaign,
            seed: 7,
        };
        let flown: Vec<RunResult> = (0..3).map(|i| problem.run_one(i, 0).unwrap().0).collect();
        for r in &flown {
            sink.append(r);
        }
        sink.finish().unwrap();
        // The run that wrote them ends (its lock is released).
        drop(dir);
        let csv = tmp.path().join("runs.csv");
        let text = std::fs::read_to_string(&csv).unwrap();
        let cut = text.len() - text.lines().last().unwrap().len() / 2 - 1;
        std::fs::write(&csv, &text[..cut]).unwrap();
        let resumed = CampaignDir::resume(tmp.path(), meta(4)).unwrap();
        assert_eq!(resumed.done_count(), 2);
        assert!(resumed.is_done(0) && resumed.is_done(1));
        assert!(!resumed.is_done(2) && !resumed.is_done(3));
        let e = CampaignDir::resume(tmp.path(), meta(5))
            .unwrap_err()
            .to_string();
        assert!(e.contains("differs") && e.contains("4 runs"), "{e}");
        // Run 2 flown again and appended after run 3 (out of order, as after a resume):
        // the results put runs.csv in index order, whole, read back equal, and summarise
        // the runs as the in-memory summary does.
        let sink = resumed.runs_sink().unwrap();
        let third = problem.run_one(3, 0).unwrap().0;
        sink.append(&third);
        sink.append(&flown[2]);
        sink.finish().unwrap();
        let written = resumed.write_results(&problem).unwrap();
        let all = [flown.clone(), vec![third]].concat();
        assert_eq!(read_runs_csv(&csv).unwrap(), all);
        assert_eq!(written.statistics.summary, super::super::summarise(&all));
        assert!(written.files.iter().any(|f| f.ends_with("summary.json")));
    }

    #[test]
    fn a_directory_that_holds_a_campaign_is_refused_unless_replaced() {
        let tmp = tempfile::tempdir().unwrap();
        drop(CampaignDir::create(tmp.path(), meta(4)).unwrap());
        std::fs::write(tmp.path().join("runs.csv"), runs_csv_header()).unwrap();
        std::fs::write(tmp.path().join("replay-3.toml"), "# old\n").unwrap();
        std::fs::write(tmp.path().join("notes.txt"), "mine\n").unwrap();
        let e = CampaignDir::create(tmp.path(), meta(6)).unwrap_err();
        assert!(e.is_bad_input(), "{e}");
        let e = e.to_string();
        assert!(
            e.contains("holds a campaign") && e.contains("--force"),
            "{e}"
        );
        assert!(tmp.path().join("replay-3.toml").exists());
        let dir = CampaignDir::replace(tmp.path(), meta(6)).unwrap();
        assert_eq!(dir.meta().runs, 6);
        assert_eq!(CampaignDir::read_meta(tmp.path()).unwrap().runs, 6);
        assert!(!tmp.path().join("replay-3.toml").exists());
        assert!(!tmp.path().join("runs.csv").exists());
        // Not a file of the campaign's: kept.
        assert!(tmp.path().join("notes.txt").exists());
    }

    #[test]
    fn a_directory_in_use_is_refused_naming_its_holder_and_left_untouched() {
        let tmp = tempfile::tempdir().unwrap();
        let first = CampaignDir::create(tmp.path(), meta(4)).unwrap();
        let json = std::fs::read(tmp.path().join("montecarlo.json")).unwrap();
        for second in [
            CampaignDir::create(tmp.path(), meta(6)),
            CampaignDir::resume(tmp.path(), meta(4)),
        ] {
            let e = second.unwrap_err();
            assert!(
                !e.is_bad_input(),
                "a busy directory is not the user's mistake: {e}"
            );
            let e = e.to_string();
            let holder = format!("pid {}", std::process::id());
            assert!(
                e.contains("being written by another run") && e.contains(&holder),
                "{e}"
            );
        }
        // Nothing of the first run's was touched (the second `create` had other settings).
        assert_eq!(
            std::fs::read(tmp.path().join("montecarlo.json")).unwrap(),
            json
        );
        drop(first);
        assert!(!tmp.path().join(LOCK_FILE).exists());
        // A lock left by a process that is gone (killed: no drop) is taken over on Linux.
        std::fs::write(
            tmp.path().join(LOCK_FILE),
            "pid 4294967295 since 0 (unix time)\n",
        )
        .unwrap();
        let taken = CampaignDir::resume(tmp.path(), meta(4));
        if Path::new("/proc/self").exists() {
            assert!(taken.is_ok(), "{taken:?}");
        }
    }

    #[test]
    fn shards_are_parsed_and_refused_by_their_text() {
        assert_eq!(parse_shard("2/3").unwrap(), (2, 3));
        for bad in ["3/2", "0/2", "1", "a/b", "1/0"] {
            let e = parse_shard(bad).unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("1 ≤ I ≤ N"), "{e}");
        }
    }
}
