"""Guettler, Schelleng and attack studies from Python against the CLI's CSVs, the
metadata in attrs, read_study_csv, the CSVs read with pandas' and the csv module's
defaults, the bow-hair and contact-memory options, and Ctrl-C."""

import csv
import json
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pandas as pd
import pytest

import rosin
from conftest import run_cli

GUETTLER = dict(
    strings="cello", string="D", body="cello", friction="friction-curve",
    beta=0.1, accel="0.25:4:5", force="0.1:2:4", duration_s=0.12,
)
GUETTLER_ARGS = [
    "guettler", "--strings", "cello", "--string", "D", "--body", "cello", "--friction",
    "friction-curve", "--beta", "0.1", "--accel", "0.25:4:5", "--force", "0.1:2:4",
    "--duration", "0.12",
]


def _fmt(values, digits):
    return ["" if np.isnan(v) else f"{v:.{digits}f}" for v in values]


def assert_grid_equal(exact, printed, what):
    """The CLI prints grid values with the precision of the grid: each within 1/100 of the
    spacing to its nearest neighbour (docs/research-cli.md), the points still distinct."""
    exact, printed = np.asarray(exact, dtype=float), np.asarray(printed, dtype=float)
    pts = np.unique(exact)
    gaps = np.diff(pts)
    if len(pts) == 1:
        np.testing.assert_array_equal(exact, printed, err_msg=what)
        return
    near = np.minimum(np.r_[np.inf, gaps], np.r_[gaps, np.inf])
    tol = 0.01 * near[np.searchsorted(pts, exact)]
    assert np.all(np.abs(exact - printed) <= tol), (what, exact, printed)
    assert len(np.unique(printed)) == len(pts), what


def test_guettler_equals_the_cli_csv(tmp):
    run_cli(*GUETTLER_ARGS, "--csv", tmp / "g.csv")
    meta = json.loads((tmp / "g.csv.json").read_text())
    df = rosin.guettler(**GUETTLER)
    assert df.attrs["params"] == meta["params"] and df.attrs["cells"] == meta["cells"] == 20
    cli = rosin.read_study_csv(tmp / "g.csv", keep_default_na=False)
    assert cli.attrs["params"] == meta["params"] and cli.attrs["kind"] == "guettler"
    assert list(cli.columns) == ["accel_mps2", "force_n", "class", "transient_periods"]
    assert_grid_equal(df["accel_mps2"], cli["accel_mps2"], "accel")
    assert_grid_equal(df["force_n"], cli["force_n"], "force")
    assert list(df["class"].astype(str)) == list(cli["class"].astype(str))
    assert _fmt(df["transient_periods"], 3) == list(cli["transient_periods"].astype(str))
    # Not a degenerate grid: both successes and failures.
    assert {"helmholtz"} < set(df["class"].astype(str))


def test_schelleng_equals_the_cli_csv(tmp):
    run_cli(
        "schelleng", "--strings", "cello", "--string", "G", "--body", "wolf", "--beta",
        "0.03:0.15:3", "--force", "0.1:3:3", "--bow-speed", "0.1", "--csv", tmp / "s.csv",
    )
    cli = rosin.read_study_csv(tmp / "s.csv", keep_default_na=False)
    df = rosin.schelleng(
        strings="cello", string="G", body="wolf", beta="0.03:0.15:3", force="0.1:3:3",
        bow_speed_mps=0.1,
    )
    assert df.attrs["params"] == cli.attrs["params"]
    for col in ["f0_hz", "beta", "force_n"]:
        assert_grid_equal(df[col], cli[col], col)
    assert list(df["class"].astype(str)) == list(cli["class"].astype(str))
    assert _fmt(df["sawtoothness"], 4) == list(cli["sawtoothness"].astype(str))


def test_attacks_equal_the_cli_csv(tmp):
    run_cli(
        "attacks", "--notes", "D3,A3", "--velocities", "80", "--transitions", "detached",
        "--note-s", "0.3", "--csv", tmp / "a.csv",
    )
    cli = rosin.read_study_csv(tmp / "a.csv", keep_default_na=False, dtype=str)
    df = rosin.attacks(notes=["D3", "A3"], velocities=[80], transitions=["detached"], note_s=0.3)
    assert df.attrs["params"] == cli.attrs["params"]
    # `comment='#'` would have cut the note names' sharps; read_study_csv keeps them.
    assert [str(k) for k in df["key"]] == list(cli["key"]) and list(df["string"]) == list(cli["string"])
    assert list(df["class"].astype(str)) == list(cli["class"].astype(str))
    for col, d in [("freq_hz", 3), ("first_slip_ms", 2), ("steady_ms", 2), ("loudness_lkfs", 2),
                   ("peak_dbfs", 2), ("first_slip_target_ms", 2), ("steady_target_ms", 2)]:
        assert _fmt(df[col], d) == list(cli[col].astype(str)), col


def test_attacks_friction_equals_the_cli_csv(tmp):
    """`friction=` is the CLI's `--friction` (the player's friction model): the same
    parameters and results, and a different contact from the default friction curve."""
    run_cli("attacks", "--notes", "D3", "--velocities", "80", "--transitions", "detached",
            "--note-s", "0.3", "--friction", "thermal-enhanced", "--csv", tmp / "t.csv")
    cli = rosin.read_study_csv(tmp / "t.csv", keep_default_na=False, dtype=str)
    kw = dict(notes=["D3"], velocities=[80], transitions=["detached"], note_s=0.3)
    df = rosin.attacks(friction="thermal-enhanced", **kw)
    assert df.attrs["params"] == cli.attrs["params"]
    assert df.attrs["params"]["friction"] == "thermal-enhanced"
    assert _fmt(df["loudness_lkfs"], 2) == list(cli["loudness_lkfs"].astype(str))
    plain = rosin.attacks(**kw)
    assert "friction" not in plain.attrs["params"]
    assert _fmt(plain["loudness_lkfs"], 2) != _fmt(df["loudness_lkfs"], 2)


def test_study_csvs_load_with_default_settings(tmp):
    """pandas.read_csv and csv.DictReader with no options read every study CSV right:
    the header, one row per cell, empty fields where a quantity does not apply, grid
    values without float noise; the metadata is in the sidecar."""
    run_cli(*GUETTLER_ARGS[:-6], "--accel", "0.5:12:24", "--force", "0.5:1:2", "--duration",
            "0.05", "--csv", tmp / "g.csv")
    run_cli("attacks", "--notes", "D3,C#4", "--velocities", "80", "--transitions", "detached",
            "--note-s", "0.3", "--csv", tmp / "a.csv")
    run_cli("schelleng", "--strings", "cello", "--string", "G", "--beta", "0.03:0.15:2",
            "--force", "0.1:3:2", "--csv", tmp / "s.csv")
    # Two shards of the Schelleng study, merged: the merged CSV is the unsharded one.
    for k in range(2):
        run_cli("schelleng", "--strings", "cello", "--string", "G", "--beta", "0.03:0.15:2",
                "--force", "0.1:3:2", "--shard", f"{k}/2", "--csv", tmp / f"s{k}.csv")
    run_cli("merge", tmp / "s0.csv", tmp / "s1.csv", "--csv", tmp / "m.csv")
    assert (tmp / "m.csv").read_bytes() == (tmp / "s.csv").read_bytes()
    for name, columns, cells in [
        ("g.csv", ["accel_mps2", "force_n", "class", "transient_periods"], 48),
        ("a.csv", ["transition", "key", "velocity", "beta", "note", "string"], 2),
        ("s.csv", ["f0_hz", "beta", "force_n", "class", "sawtoothness"], 4),
        ("s0.csv", ["f0_hz", "beta", "force_n", "class", "sawtoothness"], 2),
        ("m.csv", ["f0_hz", "beta", "force_n", "class", "sawtoothness"], 4),
    ]:
        plain = pd.read_csv(tmp / name)
        assert list(plain.columns[: len(columns)]) == columns, name
        assert len(plain) == cells, name
        with open(tmp / name, newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == cells and list(rows[0])[: len(columns)] == columns, name
        meta = json.loads((tmp / (name + ".json")).read_text())
        assert meta["columns"] == list(plain.columns), name
        assert meta["cells"] == (4 if name == "s0.csv" else cells), name
    # The analytic commands' CSVs (no metadata) read with the defaults too.
    for cmd, extra, columns, rows in [
        ("minforce", ["--from", "100", "--to", "101", "--step", "0.5"],
         ["f0_hz", "fmin_eq5_n", "fmin_eq11_n", "fmax_n"], 3),
        ("admittance", ["--from", "100", "--to", "101", "--step", "0.5"],
         ["freq_hz", "re_y", "im_y", "abs_y"], 3),
        ("qfactors", ["--num-modes", "4"], ["n", "freq_hz", "q_rigid", "q_with_body", "q_body"], 4),
    ]:
        run_cli(cmd, *extra, "--csv", tmp / f"{cmd}.csv")
        plain = pd.read_csv(tmp / f"{cmd}.csv")
        assert list(plain.columns) == columns and len(plain) == rows, cmd
        assert all(plain[c].dtype.kind == "f" or plain[c].dtype.kind == "i" for c in columns), cmd
    g = pd.read_csv(tmp / "g.csv")
    # The 0.5:12:24 grid prints its halves, not 17 digits.
    assert sorted(set(open(tmp / "g.csv").read().split("\n")[1].split(",")[:1])) == ["0.5"]
    np.testing.assert_array_equal(np.unique(g["accel_mps2"]), np.arange(1, 25) * 0.5)
    with open(tmp / "g.csv", newline="") as f:
        fields = [r["accel_mps2"] for r in csv.DictReader(f)]
    assert all(len(x) <= 4 for x in fields), fields
    # Empty, not a placeholder, where no Helmholtz motion has a transient.
    not_h = g[g["class"] != "helmholtz"]
    assert len(not_h) and not_h["transient_periods"].isna().all()
    a = pd.read_csv(tmp / "a.csv", keep_default_na=False, dtype=str)
    assert list(a["note"]) == ["D3", "C#4"] and "-" not in set(a["string"])
    df = rosin.read_study_csv(tmp / "g.csv")
    assert df.attrs["params"]["beta"] == "0.1" and df["class"].dtype == "category"
    assert df.attrs["kind"] == "guettler" and df.attrs["cells"] == 48


def test_bow_hair_and_contact_memory_change_the_result_and_equal_the_cli(tmp):
    """bow_hair= and contact_memory= as the CLI's --bow-hair and --contact-memory: the
    same metadata and rows as the CLI, another result than the defaults, the CLI's
    messages for bad values."""
    # 16 cells of 0.25 s at the gallery's beta: long enough for the growing conduction
    # window to matter (a 6-cell 0.1 s grid at beta 0.1 came out the same either way).
    small = dict(GUETTLER, beta=0.0899, accel="0.5:3:4", force="0.2:2:4", duration_s=0.25,
                 settle_periods=0)
    small_args = GUETTLER_ARGS[:-8] + ["--beta", "0.0899", "--accel", "0.5:3:4", "--force",
                                       "0.2:2:4", "--duration", "0.25", "--settle-periods", "0"]
    plain = rosin.guettler(**small)
    cases = [
        (dict(bow_hair="ribbon:0.5"), ["--bow-hair", "ribbon:0.5"]),
        (dict(friction="thermal-original", contact_memory="growing"),
         ["--friction", "thermal-original", "--contact-memory", "growing"]),
    ]
    for i, (kw, flags) in enumerate(cases):
        args = list(small_args)
        if "friction" in kw:
            args[args.index("friction-curve")] = kw["friction"]
        run_cli(*args, *[f for f in flags if f not in ("--friction", "thermal-original")],
                "--csv", tmp / f"h{i}.csv")
        cli = rosin.read_study_csv(tmp / f"h{i}.csv", keep_default_na=False)
        df = rosin.guettler(**dict(small, **kw))
        assert df.attrs["params"] == cli.attrs["params"], kw
        for k, v in [("bow-hair", kw.get("bow_hair")), ("contact-memory", kw.get("contact_memory"))]:
            assert df.attrs["params"].get(k) == v, (k, df.attrs["params"])
        assert list(df["class"].astype(str)) == list(cli["class"].astype(str)), kw
        assert _fmt(df["transient_periods"], 3) == list(cli["transient_periods"].astype(str)), kw
        base = plain if "friction" not in kw else rosin.guettler(**dict(small, friction=kw["friction"]))
        changed = [c for c in ["class", "transient_periods", "first_slip_s", "simulated_s"]
                   if not base[c].astype(str).equals(df[c].astype(str))]
        assert changed, f"{kw} changes nothing"
    a_plain = rosin.attacks(notes=["D3"], velocities=[80], transitions=["detached"], note_s=0.3)
    a_hair = rosin.attacks(notes=["D3"], velocities=[80], transitions=["detached"], note_s=0.3,
                           bow_hair="ribbon:0.5")
    assert a_hair.attrs["params"]["bow-hair"] == "ribbon:0.5"
    assert not a_plain[["first_slip_ms", "loudness_lkfs", "peak_dbfs"]].equals(
        a_hair[["first_slip_ms", "loudness_lkfs", "peak_dbfs"]])
    run_cli("attacks", "--notes", "D3", "--velocities", "80", "--transitions", "detached",
            "--note-s", "0.3", "--bow-hair", "ribbon:0.5", "--csv", tmp / "a.csv")
    cli = rosin.read_study_csv(tmp / "a.csv", keep_default_na=False, dtype=str)
    assert cli.attrs["params"] == a_hair.attrs["params"]
    assert _fmt(a_hair["loudness_lkfs"], 2) == list(cli["loudness_lkfs"])
    # The CLI's messages, with the option named as the keyword.
    for kw, flag in [(dict(bow_hair="soft"), "--bow-hair"), (dict(contact_memory="forever"), "--contact-memory")]:
        value = next(iter(kw.values()))
        out = run_cli(*small_args, flag, value, "--csv", tmp / "bad.csv", check=False)
        assert out.returncode == 2
        cli_msg = out.stderr.split(f"{flag} `{value}`: ", 1)[1].strip()
        with pytest.raises(rosin.StudyError) as e:
            rosin.guettler(**dict(small, **kw))
        name = next(iter(kw))
        assert str(e.value) == f"{name} `{value}`: {cli_msg}", (str(e.value), cli_msg)
        with pytest.raises(rosin.StudyError, match=f"{name} `{value}`"):
            rosin.attacks(notes=["D3"], velocities=[80], transitions=["detached"], note_s=0.3, **kw)


def test_bad_study_arguments_raise():
    with pytest.raises(rosin.StudyError, match="range `1:0:3`"):
        rosin.guettler(accel="1:0:3")
    with pytest.raises(rosin.StudyError, match="friction `glue`"):
        rosin.guettler(friction="glue", accel="1:2:2", force="1:2:2")
    with pytest.raises(rosin.StudyError, match="unknown instrument option"):
        rosin.guettler(accel="1:2:2", force="1:2:2", strngs="cello")
    with pytest.raises(rosin.StudyError, match="beta"):
        rosin.schelleng(beta="0.3:0.7:2", force="1:2:2")


def test_ctrl_c_interrupts_a_long_study():
    """SIGINT to a process in a long study: KeyboardInterrupt within a few seconds, not
    after the study."""
    code = textwrap.dedent(
        """
        import sys, time, rosin
        print("start", flush=True)
        t = time.time()
        try:
            rosin.guettler(accel="0.1:3:40", force="0.1:3:40", duration_s=1.0, threads=1,
                           settle_periods=0)
        except KeyboardInterrupt:
            print(f"interrupted {time.time() - t:.2f}", flush=True)
            sys.exit(0)
        print("finished", flush=True)
        """
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "start"
    time.sleep(1.0)
    sent = time.time()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=30)
    assert out.startswith("interrupted"), out
    assert time.time() - sent < 5.0
