"""Regions, certificates, the schedule, tuning, campaigns and the report from Python,
against the CLI's `--json` output for the same request."""

from __future__ import annotations

import json

import pytest

import waverider as wr
from conftest import assert_same

# Timings differ between two runs; everything else must not.
TIMINGS = ("seconds", "boxes_per_second", "timings_s")


def test_verify_region_is_the_cli_region(cli, tmp_path):
    want = cli.json(["verify", "region", "--altitude", "24000", "--mach", "5", "--samples", "512",
                     "--case", "paper-high-torque", "--box-altitude-m", "1500"])
    got = wr.verify_region(24_000, 5.0, samples=512, case="paper-high-torque", box={"altitude_m": 1500.0})
    assert assert_same(got.to_dict(), want) > 20
    # The same problem as a dict, adjusted and passed in.
    p = wr.region_problem(24_000, 5.0, case="paper-high-torque")
    p["region"]["samples"] = 512
    p["region"]["half_widths"]["altitude_m"] = 1500.0
    assert wr.verify_region(problem=p).to_dict() == got.to_dict()
    # Files under out, as the CLI writes them.
    r = wr.verify_region(24_000, 5.0, samples=64, out=tmp_path / "py")
    names = {f.split("/")[-1] for f in r.files}
    assert {"samples.csv", "region.json"} <= names and any(n.endswith(".png") for n in names)


def test_the_integral_laws_region_is_the_clis_and_certify_says_why_not(cli):
    # W_I over the box extended by the estimates (docs/integral-law.md §9b).
    want = cli.json(["verify", "region", "--altitude", "24000", "--mach", "5", "--samples", "512",
                     "--law", "integral", "--box-b-hat-deg", "2"])
    got = wr.verify_region(24_000, 5.0, samples=512, law="integral", estimates={"attitude_deg": 2.0})
    assert want["law"] == "integral" and want["estimate_half_widths"]["attitude_deg"] == 2.0
    assert assert_same(got.to_dict(), want) > 20
    assert "w_i_dot" in got.worst["extended"]
    # The gains' own law is used when no law is given.
    p = wr.region_problem(24_000, 5.0, gains=wr.Gains().with_law("integral"))
    assert p["integral_law"]["t_integral_s"] == 30.0
    # No certificate: the measured obstruction, exit 1 on the command line, raised here.
    code, message = cli.error(["verify", "certify", "--altitude", "24000", "--mach", "5",
                               "--law", "integral"])
    assert code == 1 and "altitude-integral" in message
    with pytest.raises(wr.WaveriderError) as e:
        wr.verify_certify(24_000, 5.0, law="integral")
    assert str(e.value) == message


def test_a_bad_region_problem_is_refused_by_name(cli):
    code, message = cli.error(["verify", "region", "--altitude", "24000", "--mach", "5",
                               "--box-speed-mps", "-1"])
    assert code == 2
    with pytest.raises(ValueError) as e:
        wr.verify_region(24_000, 5.0, box={"speed_mps": -1.0})
    assert str(e.value) == message
    with pytest.raises(ValueError, match="unknown field `speed`"):
        wr.verify_region(24_000, 5.0, box={"speed": 1.0})
    with pytest.raises(ValueError, match="region.samples"):
        wr.verify_region(24_000, 5.0, samples=-3)
    with pytest.raises(ValueError, match="unknown case"):
        wr.verify_region(24_000, 5.0, case="windy")


def test_verify_certify_and_the_re_check_are_the_clis(cli, tmp_path):
    args = ["verify", "certify", "--altitude", "24000", "--mach", "5", "--max-boxes", "3000"]
    want = cli.json([*args, "--out", str(tmp_path / "cli")], ok_codes=(1,))
    got = wr.verify_certify(24_000, 5.0, max_boxes=3000, out=tmp_path / "py")
    assert got.outcome == "budget-exhausted" == want["outcome"]
    assert assert_same(got.to_dict(), want, ignore=(*TIMINGS, "files")) > 8
    cert = tmp_path / "py" / "certificate.json"
    assert json.loads(cert.read_text())["format"] == "waverider-certificate-2"
    want = cli.json(["verify", "check-certificate", str(cert)], ok_codes=(1,))
    verdict = wr.check_certificate(cert)
    assert assert_same(verdict.to_dict(), want) >= 1
    assert verdict.valid is False and verdict.leaves == want["leaves"] > 0


def test_schedule_is_the_cli_schedule(cli):
    want = cli.json(["schedule", "--points", "5", "--model", "design"])
    got = wr.schedule(points=5, model="design")
    assert assert_same(got.to_dict(), want) > 100


def test_tune_on_two_iterations_is_the_cli_tune(cli, tmp_path):
    want = cli.json(["tune", "--max-iterations", "2", "--write", str(tmp_path / "cli.toml")])
    calls = []
    got = wr.tune(max_iterations=2, write=tmp_path / "py.toml", progress=lambda d, t: calls.append((d, t)))
    assert assert_same(got.to_dict(), want, ignore=("files",)) > 100
    assert got.status.kind == want["status"]["kind"]
    assert (tmp_path / "py.toml").read_text().split("\n", 1)[1] == (tmp_path / "cli.toml").read_text().split("\n", 1)[1]
    assert got.tuned_gains.to_dict()["k_h"] == want["gains"]["k_h"]
    assert calls and all(t == 2.0 for _, t in calls)


def test_the_integral_law_is_tuned_as_the_cli_tunes_it(cli, tmp_path):
    want = cli.json(["tune", "--law", "integral", "--max-iterations", "1",
                     "--write", str(tmp_path / "cli.toml")])
    got = wr.tune(law="integral", max_iterations=1, write=tmp_path / "py.toml")
    assert assert_same(got.to_dict(), want, ignore=("files",)) > 100
    assert "t_integral_s" in {v[0] for v in want["variables"]}
    assert got.tuned_gains.law == "integral"
    assert got.tuned_gains.to_dict()["integral"]["c_pitch_s2"] == want["integral_gains"]["c_pitch_s2"]


def test_the_lqr_is_tuned_as_the_cli_tunes_it(cli, tmp_path):
    """The LQR's weights (``law="lqr"``), three iterations: the CLI's result and file."""
    want = cli.json(["tune", "--law", "lqr", "--max-iterations", "3",
                     "--write", str(tmp_path / "cli.toml")])
    got = wr.tune(law="lqr", max_iterations=3, write=tmp_path / "py.toml")
    assert assert_same(got.to_dict(), want, ignore=("files",)) > 100
    assert want["law"] == "lqr" and "gains" not in want
    assert {v[0] for v in want["variables"]} >= {"altitude_m", "delta_deg", "altitude_clip_m"}
    assert got.tuned_gains.law == "lqr"
    assert (tmp_path / "py.toml").read_text().split("\n", 1)[1] == (tmp_path / "cli.toml").read_text().split("\n", 1)[1]


def test_a_campaign_of_the_lqr_is_the_clis(cli):
    """The third law (``law="lqr"``) in a campaign: the same runs as the CLI's, to 1e-12."""
    want = cli.json(["montecarlo", "--scenario", "unhealthy-launch", "--runs", "12", "--seed", "5", "--law", "lqr"])
    got = wr.montecarlo("unhealthy-launch", 12, seed=5, law="lqr")
    assert assert_same(got.to_dict(), want) > 30
    assert got.summary.runs == 12


def test_a_campaign_of_20_runs_is_the_cli_campaign(cli, tmp_path):
    want = cli.json(["montecarlo", "--scenario", "altitude-step", "--runs", "20", "--seed", "7"])
    got = wr.montecarlo("altitude-step", 20, seed=7)
    assert assert_same(got.to_dict(), want) > 30
    # Threads do not change the runs; a directory holds them all.
    again = wr.montecarlo("altitude-step", 20, seed=7, threads=1, out=tmp_path / "mc")
    assert again.summary.to_dict() == got.summary.to_dict()
    runs_csv = (tmp_path / "mc" / "runs.csv").read_text().splitlines()
    assert len(runs_csv) == 1 + 20
    # Resuming a finished campaign flies nothing and gives the same summary.
    resumed = wr.montecarlo("altitude-step", 20, seed=7, resume=tmp_path / "mc")
    assert resumed.summary.to_dict() == got.summary.to_dict()
    # A directory that holds a campaign is not started anew unless asked (force=True).
    with pytest.raises(ValueError, match="holds a campaign.*--force"):
        wr.montecarlo("altitude-step", 5, seed=7, out=tmp_path / "mc")
    assert len((tmp_path / "mc" / "runs.csv").read_text().splitlines()) == 1 + 20
    anew = wr.montecarlo("altitude-step", 5, seed=7, out=tmp_path / "mc", force=True)
    assert anew.summary.runs == 5
    assert len((tmp_path / "mc" / "runs.csv").read_text().splitlines()) == 1 + 5


def test_the_quick_report_is_the_cli_report(cli, tmp_path):
    want = cli.json(["report", "--quick", "--out", str(tmp_path / "cli")])
    got = wr.report(tmp_path / "py", quick=True)
    assert assert_same(got.findings.to_dict(), want["findings"]) > 5
    assert assert_same(got.settings.to_dict(), want["settings"]) > 5
    py_files = sorted(p.split("/")[-1] for p in got.files)
    cli_files = sorted(p.split("/")[-1] for p in want["files"])
    assert py_files == cli_files and "report.html" in py_files
