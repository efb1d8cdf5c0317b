"""Design sweeps: evaluate_designs against the independent Pinocchio reference, infeasible
designs as rows, design column names, pluggable metrics, bag trajectories, the CLI (resume after
kill -9, bad input), sweep-plot. Dask: test_sweep_dask.py."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.cli.main import main
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_dynamics.sweep.evaluate import (SweepError, evaluate_designs, per_actuator,
                                         trajectory_from_bag)
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

REPO = Path(__file__).resolve().parent.parent
ROBOT = REPO / "config" / "robots" / "3RRR.yaml"
RTOL = 1e-8


@pytest.fixture(scope="module")
def model():
    return load_model(ROBOT)


@pytest.fixture(scope="module")
def short_path(model):
    """1 s at 50 Hz, twice the default amplitude: 51 states (the reference is slow)."""
    return smooth_trajectory(model.definition, model.values, duration=1.0, rate=50.0, amplitude_scale=2.0)


def reference_metrics(definition, values, tr):
    """The standard metrics from the Pinocchio reference, state by state."""
    ref = ReferenceModel(definition, values)
    rows = [ref.inverse_dynamics(*(a[k] for a in tr.arrays())) for k in range(len(tr))]
    tau = np.array([r["actuator_efforts"] for r in rows])
    q = np.array([r["actuator_positions"] for r in rows])
    qd = np.array([r["actuator_velocities"] for r in rows])
    power = np.abs(tau * qd).sum(axis=1)
    return {"peak_effort": np.abs(tau).max(axis=0), "rms_effort": np.sqrt((tau ** 2).mean(axis=0)),
            "peak_velocity": np.abs(qd).max(axis=0), "min_position": q.min(axis=0), "max_position": q.max(axis=0),
            "energy": np.trapezoid(power, tr.t),
            "max_condition": max(np.linalg.cond(r["inverse_jacobian"], 1) for r in rows)}


def test_metrics_agree_with_the_pinocchio_reference(model, short_path):
    """Two dimensionings with other constants, masses, payload and in-plane gravity."""
    designs = pd.DataFrame({"l1": [0.42, 0.37], "l2": [0.33, 0.38], "rb": [0.58, 0.62], "rp": [0.16, 0.13],
                            "links[1].mass": [1.1, 0.7], "platform.mass": [2.0, 2.8], "payload_mass": [0.5, 0.0],
                            "gravity_y": [-9.81, -3.0], "gravity_z": [0.0, -9.0]})
    res = evaluate_designs(model, designs, short_path, progress=False)
    assert list(res.columns[:9]) == list(designs.columns) and len(res) == 2
    assert res["feasible"].all() and (res["reason"] == "").all()
    d = model.definition
    for k, row in designs.iterrows():
        # the payload (at the platform origin, no inertia of its own) adds only mass to the platform
        values = d.values(constants={n: row[n] for n in ("l1", "l2", "rb", "rp")},
                          platform={"mass": row["platform.mass"] + row["payload_mass"]},
                          links=[None, {"mass": row["links[1].mass"]}], gravity=[0.0, row["gravity_y"], row["gravity_z"]])
        expected = reference_metrics(d, values, short_path)
        for name, want in expected.items():
            cols = [f"{name}_{a}" for a in model.actuator_names] if np.ndim(want) else [name]
            got = res.loc[k, cols].to_numpy(dtype=float)
            np.testing.assert_allclose(got, np.atleast_1d(want), rtol=RTOL, atol=1e-12, err_msg=f"design {k} {name}")


def test_bag_trajectory_gives_the_recorded_peak_efforts(model):
    """bags/3RRR.mcap holds the expected efforts from the Pinocchio reference at the definition's values."""
    from pkm_dynamics.bags.reader import efforts, read_bag

    tr = trajectory_from_bag(REPO / "bags" / "3RRR.mcap")
    recorded = efforts(read_bag(REPO / "bags" / "3RRR.mcap")).effort
    res = evaluate_designs(model, {"l1": [model.values.constants["l1"]]}, tr, progress=False)
    got = res.loc[0, [f"peak_effort_{a}" for a in model.actuator_names]].to_numpy(dtype=float)
    np.testing.assert_allclose(got, np.abs(recorded).max(axis=0), rtol=RTOL)
    assert tr.t[0] == 0 and abs(tr.t[-1] - 2.0) < 1e-9


def first_out_of_reach(values, tr, reach):
    """First state at which some coupling point is farther than ``reach`` from its leg base (geometry only)."""
    for k in range(len(tr)):
        rot = tr.rotation[k]
        for leg in values.legs:
            if np.linalg.norm(tr.position[k] + rot @ leg.coupling - leg.base_position) > reach:
                return k
    return None


def test_infeasible_designs_are_rows_with_a_reason(model):
    tr = smooth_trajectory(model.definition, model.values, duration=2.0, rate=200.0)
    designs = {"l1": [0.20, 0.25, 0.40], "l2": [0.20, 0.2025, 0.35]}
    res = evaluate_designs(model, designs, tr, progress=False)
    assert res["feasible"].tolist() == [False, False, True]
    assert res.loc[0, "reason"].startswith("definition: legs[") and "home" in res.loc[0, "reason"]
    # design 1 reaches home (0.4525 m > rb - rp = 0.45 m) but not the whole path
    k_geo = first_out_of_reach(model.definition.values(constants={"l1": 0.25, "l2": 0.2025}), tr, 0.4525)
    assert k_geo is not None and k_geo > 0
    reason = res.loc[1, "reason"]
    assert reason.split(":")[0] in ("ik_failure", "singular") and "state " in reason, reason
    k = int(reason.split("state ")[1].split(":")[0])
    assert k_geo - 3 <= k <= k_geo, (k, k_geo, reason)
    assert res.loc[[0, 1]].drop(columns=["l1", "l2", "feasible", "reason"]).isna().all().all()
    assert np.isfinite(res.loc[2, "peak_effort_leg1_q1"]) and all(len(r) <= 300 for r in res["reason"])


@pytest.mark.parametrize("column", ["l7", "links[5].mass", "platform.colour", "gravity_w", "payload_com_q", "mass"])
def test_unknown_design_column_names_it(model, short_path, column):
    with pytest.raises(SweepError) as err:
        evaluate_designs(model, {column: [1.0]}, short_path, progress=False)
    assert repr(column) in str(err.value) and len(str(err.value)) <= 500


def test_bad_tables_and_metrics(model, short_path):
    with pytest.raises(SweepError, match="different lengths"):
        evaluate_designs(model, {"l1": [0.4, 0.41], "l2": [0.35]}, short_path, progress=False)
    with pytest.raises(SweepError, match="expected numbers"):
        evaluate_designs(model, pd.DataFrame({"l1": ["a"]}), short_path, progress=False)
    with pytest.raises(SweepError, match="Trajectory"):
        evaluate_designs(model, {"l1": [0.4]}, short_path.arrays(), progress=False)
    with pytest.raises(SweepError, match="returned shape"):
        evaluate_designs(model, {"l1": [0.4]}, short_path, metrics={"bad": lambda p: p.efforts[0]}, progress=False)


def test_custom_metrics_and_dict_input(model, short_path):
    @per_actuator
    def mean_effort(p):
        return p.efforts.mean(axis=0)

    def peak_force_x(p):
        return float(np.abs(p.platform_wrench[:, 0]).max())

    designs = {"l1": np.array([0.38, 0.41, 0.44]), "rp": np.array([0.14, 0.15, 0.16])}
    res = evaluate_designs(model, designs, short_path, metrics=[mean_effort, peak_force_x], chunk_size=2,
                           progress=False)
    assert list(res.columns) == ["l1", "rp", "feasible", "reason"] + [f"mean_effort_{a}" for a in model.actuator_names] \
        + ["peak_force_x"]
    frame = evaluate_designs(model, pd.DataFrame(designs), short_path, metrics=[mean_effort, peak_force_x],
                             progress=False)
    pd.testing.assert_frame_equal(res, frame, check_exact=True)
    for k in range(3):   # the same numbers as the model's own batch call for that design
        m = model.with_values(constants={"l1": designs["l1"][k], "rp": designs["rp"][k]})
        r = m.inverse_dynamics(*short_path.arrays(), data=m.create_data())
        np.testing.assert_allclose(res.loc[k, "peak_force_x"], np.abs(r.platform_wrench[:, 0]).max(), rtol=0)


@pytest.mark.parametrize("robot,column,value", [("6UPS", "rp", 0.28), ("3RPR", "rb", 0.62), ("delta", "l2", 0.72)])
def test_other_structures(robot, column, value):
    """Robots with 6 and 3 actuators, prismatic actuators; κ₁ as numpy's 1-norm condition number."""
    m = load_model(REPO / "config" / "robots" / f"{robot}.yaml")
    tr = smooth_trajectory(m.definition, m.values, duration=0.5, rate=100.0)
    res = evaluate_designs(m, {column: [value]}, tr, progress=False)
    assert res.loc[0, "feasible"], res.loc[0, "reason"]
    d = m.with_values(constants={column: value})
    r = d.inverse_dynamics(*tr.arrays(), data=d.create_data())
    kappa = max(np.linalg.cond(j, 1) for j in r.inverse_jacobian)
    assert abs(res.loc[0, "max_condition"] - kappa) <= 1e-9 * kappa
    assert len([c for c in res.columns if c.startswith("peak_effort_")]) == m.dof


# robots outside config/robots (test/robots: other structures, full inertias, off-axis CoMs)
OUTSIDE = sorted((REPO / "test" / "robots").glob("*.yaml"))


@pytest.mark.slow       # generates each model on first use
@pytest.mark.parametrize("path", OUTSIDE, ids=lambda p: p.stem)
def test_robots_outside_config_robots_agree_with_the_reference(path):
    m = load_model(path)
    tr = smooth_trajectory(m.definition, m.values, duration=0.5, rate=40.0)
    name = sorted(m.definition.constants)[0]
    design = {name: m.values.constants[name] * 1.02, "platform.mass": m.values.platform.mass * 1.3, "gravity_x": 2.0}
    res = evaluate_designs(m, {k: [v] for k, v in design.items()}, tr, progress=False)
    assert res.loc[0, "feasible"], res.loc[0, "reason"]
    g = m.values.gravity.copy()
    g[0] = 2.0
    values = m.definition.values(constants={name: design[name]}, platform={"mass": design["platform.mass"]}, gravity=g)
    for metric, want in reference_metrics(m.definition, values, tr).items():
        cols = [f"{metric}_{a}" for a in m.actuator_names] if np.ndim(want) else [metric]
        np.testing.assert_allclose(res.loc[0, cols].to_numpy(dtype=float), np.atleast_1d(want), rtol=RTOL,
                                   atol=1e-12, err_msg=f"{path.stem} {metric}")


# ---- CLI ---------------------------------------------------------------------------------------
def run_cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("args,needle", [
    (["--grid", "l1=0.3:0.5"], "expected NAME=START:STOP:COUNT"),
    (["--grid", "l1=0.3:0.5:0"], "COUNT must be >= 1"),
    (["--grid", "l1=0.3:nan:3"], "finite"),
    (["--grid", "l9=0.3:0.5:3"], "'l9'"),
    (["--random", "5", "--range", "l1=0.5:0.3"], "LO must be < HI"),
    (["--random", "5"], "--range"),
    (["--range", "l1=0.3:0.5"], "--random"),
    (["--grid", "l1=0.3:0.5:2", "--grid", "l1=0.3:0.5:2"], "more than once"),
    (["--grid", "l1=0.3:0.5:2", "--workers", "0"], "--workers"),
    (["--grid", "l1=0.3:0.5:100000000000"], "at most"),
    (["--grid", "l1=0.3:0.5:2", "--grid", "l2=0.3:0.5:100000", "--grid", "rb=0.5:0.7:1000"], "at most"),
    (["--random", "3", "--seed", "-1", "--range", "l1=0.3:0.5"], "--seed"),
    (["--grid", "l1=0.3:0.5:2", "--duration", "-1"], "duration"),
    (["--grid", "l1=0.3:0.5:2", "--chunk-size", "0"], "chunk_size"),
    (["--grid", "l1=0.3:0.5:2", "--scheduler", "localhost"], "--scheduler"),
    (["--grid", "l1=0.3:0.5:2", "--out", "results.txt"], ".parquet or .csv"),
    (["--grid", "l1=0.3:0.5:2", "--trajectory", "nothing.txt"], "builtin"),
    (["--grid", "l1=0.3:0.5:2", "--trajectory", "missing.mcap"], "missing.mcap"),
])
def test_cli_bad_input_is_one_line_exit_2(capsys, tmp_path, args, needle):
    out_args = [] if "--out" in args else ["--out", str(tmp_path / "r.csv")]
    code, out, err = run_cli(capsys, "sweep", str(ROBOT), *args, *out_args)
    assert code == 2 and needle in err and err.count("\n") == 1 and len(err) <= 500, err
    assert not (tmp_path / "r.csv").exists()


def test_cli_grid_random_resume_and_plot(capsys, tmp_path):
    out = tmp_path / "r.parquet"
    args = ["sweep", str(ROBOT), "--grid", "l1=0.3:0.5:3", "--grid", "l2=0.3:0.4:2", "--random", "2", "--seed", "7",
            "--range", "rp=0.12:0.18", "--duration", "0.5", "--rate", "100", "--workers", "1", "--chunk-size", "5",
            "--no-progress", "--out", str(out)]
    code, _, err = run_cli(capsys, *args)
    assert code == 0, err
    first = pd.read_parquet(out)
    assert len(first) == 12 and list(first.columns[:3]) == ["l1", "l2", "rp"]
    assert len(first[["l1", "l2"]].drop_duplicates()) == 6 and first["rp"].nunique() == 2
    assert first["rp"].between(0.12, 0.18).all()
    chunks = sorted(next(tmp_path.glob("r.parquet.chunks-*")).glob("chunk-*.parquet"))
    assert len(chunks) == 3
    chunks[1].unlink()                                      # as if the run had been killed in chunk 1
    chunks[2].write_bytes(b"PAR1 damaged")                  # an unreadable chunk is recomputed
    out.unlink()
    code, _, err = run_cli(capsys, *args)
    assert code == 0 and "3 chunks, 1 already done" in err, err
    pd.testing.assert_frame_equal(pd.read_parquet(out), first, check_exact=True)
    code, _, err = run_cli(capsys, *args[:-2], "--out", str(tmp_path / "r.csv"))   # another output, same chunks
    assert code == 0 and "0 already done" in err    # the folder is keyed by the output's name
    png = tmp_path / "map.png"
    code, text, err = run_cli(capsys, "sweep-plot", str(out), "--x", "l1", "--y", "rp", "--color",
                              "peak_effort_leg1_q1", "--out", str(png))
    assert code == 0 and png.stat().st_size > 1000 and "heat map" in text, err
    code, text, err = run_cli(capsys, "sweep-plot", str(out), "--x", "l1", "--y", "nope", "--color", "energy",
                              "--out", str(png))
    assert code == 2 and "'nope'" in err and err.count("\n") == 1


def test_cli_resume_recomputes_a_chunk_whose_results_were_edited(capsys, tmp_path):
    """The design columns of an edited chunk still match; its checksum does not, so it is recomputed."""
    out = tmp_path / "r.parquet"
    args = ["sweep", str(ROBOT), "--grid", "l1=0.3:0.5:4", "--duration", "0.3", "--rate", "100", "--workers", "1",
            "--chunk-size", "2", "--no-progress", "--out", str(out)]
    code, _, err = run_cli(capsys, *args)
    assert code == 0, err
    first = pd.read_parquet(out)
    chunk = sorted(next(tmp_path.glob("r.parquet.chunks-*")).glob("chunk-*.parquet"))[1]
    edited = pd.read_parquet(chunk)
    edited["peak_effort_leg1_q1"] = 1e-9                     # results edited, design column l1 unchanged
    edited.to_parquet(chunk, index=False)
    code, _, err = run_cli(capsys, *args)
    assert code == 0 and "2 chunks, 1 already done" in err, err
    pd.testing.assert_frame_equal(pd.read_parquet(out), first, check_exact=True)
    chunk.with_suffix(".sha256").unlink()                   # killed between the chunk and its checksum
    code, _, err = run_cli(capsys, *args)
    assert code == 0 and "2 chunks, 1 already done" in err, err
    code, _, err = run_cli(capsys, *args)
    assert code == 0 and "2 chunks, 2 already done" in err, err


def test_sweep_plot_refuses_a_text_column(capsys, tmp_path):
    res = pd.DataFrame({"l1": np.repeat([0.2, 0.3], 2), "l2": np.tile([0.2, 0.3], 2), "feasible": [False, True, True, True],
                        "reason": ["ik_failure: leg 1", "", "", ""], "energy": np.arange(4.0)})
    res.to_csv(tmp_path / "r.csv", index=False)
    res.to_parquet(tmp_path / "r.parquet", index=False)
    for results in ("r.csv", "r.parquet"):
        for option in ("--color", "--x"):
            argv = {"--x": "l1", "--y": "l2", "--color": "energy", option: "reason"}
            code, _, err = run_cli(capsys, "sweep-plot", str(tmp_path / results), *[a for kv in argv.items() for a in kv],
                                   "--out", str(tmp_path / "m.png"))
            assert code == 2 and err.count("\n") == 1 and f"{option} 'reason': not a number column" in err, err
            assert "energy" in err and not (tmp_path / "m.png").exists()


def test_sweep_plot_marks_infeasible_designs(capsys, tmp_path):
    import matplotlib.image

    res = pd.DataFrame({"l1": np.repeat([0.2, 0.3, 0.4], 3), "l2": np.tile([0.2, 0.3, 0.4], 3),
                        "feasible": [False] + [True] * 8, "energy": np.arange(9.0)})
    res.loc[0, "energy"] = np.nan
    res.to_csv(tmp_path / "r.csv", index=False)
    code, text, _ = run_cli(capsys, "sweep-plot", str(tmp_path / "r.csv"), "--x", "l1", "--y", "l2", "--color",
                            "energy", "--out", str(tmp_path / "m.png"))
    assert code == 0 and "heat map of 9 designs (1 infeasible marked)" in text
    res.iloc[:5].to_csv(tmp_path / "s.csv", index=False)    # not a full grid: scatter
    code, text, _ = run_cli(capsys, "sweep-plot", str(tmp_path / "s.csv"), "--x", "l1", "--y", "l2", "--color",
                            "energy", "--out", str(tmp_path / "s.png"))
    assert code == 0 and text.startswith("scatter") and matplotlib.image.imread(tmp_path / "s.png").ndim == 3


@pytest.mark.slow       # two CLI processes: 5-20 s on the shared machine
def test_cli_kill_9_loses_only_chunks_in_flight(tmp_path):
    out = tmp_path / "r.csv"
    cmd = [sys.executable, "-m", "pkm_dynamics", "sweep", str(ROBOT), "--grid", "l1=0.35:0.45:30", "--grid",
           "l2=0.3:0.4:30", "--duration", "0.5", "--rate", "100", "--workers", "1", "--chunk-size", "30",
           "--no-progress", "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 60
    folder = None
    while time.monotonic() < deadline and proc.poll() is None:
        folder = next(tmp_path.glob("r.csv.chunks-*"), None)
        if folder and len(list(folder.glob("chunk-*.parquet"))) >= 3:
            break
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep finished before it could be killed; make it longer"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done = sorted(folder.glob("chunk-*.parquet"))
    assert 3 <= len(done) < 30 and not out.exists()
    for f in done:                       # every file there is a whole chunk
        assert len(pd.read_parquet(f)) == 30
    rerun = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert rerun.returncode == 0, rerun.stderr
    assert f"30 chunks, {len(done)} already done" in rerun.stderr
    res = pd.read_csv(out)
    assert len(res) == 900 and len(res[["l1", "l2"]].drop_duplicates()) == 900


def test_payload_models_reused_in_a_chunk_give_the_same_numbers(model, short_path):
    """Payload grid × constants: the per-chunk payload model gives what payload-last gives."""
    designs = pd.DataFrame({"l1": [0.38, 0.41, 0.38, 0.41], "payload_mass": [0.5, 0.5, 1.5, 1.5],
                            "payload_com_x": [0.02, 0.02, -0.01, -0.01], "payload_inertia_xx": [0.006] * 4,
                            "payload_inertia_yy": [0.006] * 4, "payload_inertia_zz": [0.01] * 4})
    res = evaluate_designs(model, designs, short_path, progress=False)
    for k, row in designs.iterrows():
        m = model.with_values(constants={"l1": row["l1"]}).with_payload(
            row["payload_mass"], com=[row["payload_com_x"], 0, 0], inertia=[0.006, 0.006, row["payload_inertia_zz"], 0, 0, 0])
        r = m.inverse_dynamics(*short_path.arrays(), data=m.create_data())
        want = np.abs(r.actuator_efforts).max(axis=0)
        assert res.loc[k, [f"peak_effort_{a}" for a in model.actuator_names]].tolist() == want.tolist()
    bad = evaluate_designs(model, {"payload_mass": [-1.0]}, short_path, progress=False)
    assert not bad.loc[0, "feasible"] and bad.loc[0, "reason"].startswith("invalid_state: payload mass")


def test_cluster_slices_cover_every_design_once_in_equal_chunks():
    from pkm_dynamics.sweep.evaluate import cluster_slices
    for workers in (1, 2, 3, 8):
        for n in list(range(0, 300)) + [1000, 1001, 4097]:
            slices = cluster_slices(n, workers, largest=128)
            covered = [i for s in slices for i in range(s.start, s.stop)]
            assert covered == list(range(n)), (n, workers)
            sizes = [s.stop - s.start for s in slices]
            assert all(0 < k <= 128 for k in sizes), (n, workers, sizes)
            assert max(sizes, default=0) - min(sizes, default=0) <= 1, (n, workers, sizes)
            if n >= workers * 128:       # enough work: every worker gets the same number of chunks
                assert len(slices) % workers == 0, (n, workers, len(slices))
