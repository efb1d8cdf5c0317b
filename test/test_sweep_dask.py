"""Sweeps on Dask (loopback only): a 2-worker LocalCluster gives the serial results bit for bit, a
worker killed mid-run has its chunks retried (no design lost or duplicated), a scheduler that does
not answer is one line and exit 2 within 10 s, the package refuses bytes that do not match."""

import os
import signal
import socket
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pkm_dynamics import ArtifactError, load_model
from pkm_dynamics.cli.main import main
from pkm_dynamics.sweep.evaluate import (STANDARD_METRICS, SweepError, design_table,
                                         evaluate_designs, package_model, package_model_load,
                                         run_chunks)
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

REPO = Path(__file__).resolve().parent.parent
ROBOT = REPO / "config" / "robots" / "3RRR.yaml"


@pytest.fixture(scope="module")
def model():
    return load_model(ROBOT)


@pytest.fixture(scope="module")
def client():
    from pkm_dynamics.cli.sweep import close_client, open_client

    c, cluster = open_client(2, None)       # the CLI's LocalCluster: 2 processes on 127.0.0.1
    yield c
    close_client(c, cluster)


def grid(n1, n2):
    l1, l2 = np.meshgrid(np.linspace(0.15, 0.55, n1), np.linspace(0.15, 0.5, n2), indexing="ij")
    return pd.DataFrame({"l1": l1.ravel(), "l2": l2.ravel(), "payload_mass": np.linspace(0, 1, n1 * n2)})


def test_two_workers_give_the_serial_results(model, client):
    tr = smooth_trajectory(model.definition, model.values, duration=1.0, rate=200.0)
    designs = grid(8, 6)
    serial = evaluate_designs(model, designs, tr, chunk_size=5, progress=False)
    assert 0 < serial["feasible"].sum() < len(designs)        # both kinds of rows are compared
    for chunk_size in (5, None):   # twice: the second run's scattered model and trajectory are its own
        parallel = evaluate_designs(model, designs, tr, client=client, chunk_size=chunk_size, progress=False)
        pd.testing.assert_frame_equal(parallel, serial, check_exact=True)


def test_a_killed_worker_has_its_chunks_retried(model, client):
    tr = smooth_trajectory(model.definition, model.values, duration=1.0, rate=250.0)
    designs = grid(16, 10)
    slices = {i: slice(i * 4, i * 4 + 4) for i in range(40)}
    pids = client.run(os.getpid)
    killed = []

    def kill_a_busy_worker(i, df):
        if killed:
            return
        busy = [w for w, keys in client.processing().items() if keys and w in pids]
        if busy:
            os.kill(pids[busy[0]], signal.SIGKILL)
            killed.append(busy[0])

    table = design_table(designs)
    got = run_chunks(model, table, slices, tr, dict(STANDARD_METRICS), client=client, progress=False,
                     on_chunk=kill_a_busy_worker)
    assert killed, "no worker was busy when the first chunk finished"
    assert sorted(got) == list(range(40))
    result = pd.concat([got[i] for i in sorted(got)], ignore_index=True)
    serial = evaluate_designs(model, designs, tr, chunk_size=4, progress=False)
    pd.testing.assert_frame_equal(result, serial, check_exact=True)
    deadline = time.monotonic() + 30           # the nanny restarts the killed worker (a new process)
    while time.monotonic() < deadline and len(client.run(os.getpid)) < 2:
        time.sleep(0.2)
    assert pids[killed[0]] not in client.run(os.getpid).values()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unreachable_scheduler_is_one_line_within_10_s(capsys, tmp_path):
    t0 = time.monotonic()
    code = main(["sweep", str(ROBOT), "--grid", "l1=0.38:0.42:3", "--scheduler", f"tcp://127.0.0.1:{free_port()}",
                 "--no-progress", "--out", str(tmp_path / "r.csv")])
    elapsed = time.monotonic() - t0
    err = capsys.readouterr().err.splitlines()
    assert code == 2 and elapsed < 10, (code, elapsed)
    assert len(err) == 1 and err[0].startswith("pkm-dynamics: sweep: --scheduler tcp://127.0.0.1:"), err
    assert "no Dask scheduler" in err[0] and len(err[0]) <= 500 and not (tmp_path / "r.csv").exists()


def test_cli_on_an_existing_scheduler(model, client, capsys, tmp_path):
    args = ["sweep", str(ROBOT), "--grid", "l1=0.3:0.5:4", "--grid", "rb=0.55:0.65:3", "--duration", "0.5", "--chunk-size",
            "3", "--no-progress"]
    assert main(args + ["--scheduler", client.scheduler.address, "--out", str(tmp_path / "d.csv")]) == 0
    assert main(args + ["--workers", "1", "--out", str(tmp_path / "s.csv")]) == 0
    capsys.readouterr()
    assert (tmp_path / "d.csv").read_bytes() == (tmp_path / "s.csv").read_bytes()


def test_the_package_refuses_other_bytes(model, tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    package = package_model(model)
    files = dict(package.files)
    module = model.info["module"]
    files[module] = files[module] + b"\n# edited\n"
    with pytest.raises(ArtifactError) as err:        # model.json's checksum no longer matches the module
        package_model_load(replace(package, files=tuple(files.items())))
    assert "checksum" in str(err.value)
    with pytest.raises(SweepError, match="differs from the client's"):
        package_model_load(replace(package, values_sha256="0" * 64))
    assert package_model_load(package).values_sha256 == model.values_sha256


FAULTS_SCRIPT = r'''
import resource, sys
import numpy as np, pandas as pd
from pkm_dynamics import load_model
from pkm_dynamics import sweep
from pkm_dynamics.kinematics.trajectory import smooth_trajectory
model = load_model("3RRR")
tr = smooth_trajectory(model.definition, model.values, duration=2.0, rate=500.0)
rng = np.random.default_rng(0)
table = sweep.design_table(pd.DataFrame({k: v * rng.uniform(0.97, 1.03, 60)
                                         for k, v in model.values.constants.items()}))
metrics = sweep.metric_table(None)
package = sweep.package_model(model)

def faults_per_design(run):
    run(table.iloc[:10])                                          # warm-up
    f0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    run(table.iloc[10:])
    return (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - f0) / 50

plain = faults_per_design(lambda t: sweep.evaluate_chunk(model, t, tr, metrics))
tuned = faults_per_design(lambda t: sweep.evaluate_chunk_remote(package, t, tr, metrics))
print(plain, tuned, sweep.keep_heap_memory())
'''


def test_a_worker_reuses_its_heap_under_the_nannys_malloc_settings(tmp_path):
    """As a Dask Nanny starts a worker (MALLOC_TRIM_THRESHOLD_=65536): the plain chunk faults in
    fresh pages for every design, the worker's chunk (keep_heap_memory) does not."""
    import platform
    import subprocess
    import sys
    if platform.libc_ver()[0] != "glibc":
        pytest.skip("mallopt is glibc's")
    env = dict(os.environ, MALLOC_TRIM_THRESHOLD_="65536")
    out = subprocess.run([sys.executable, "-c", FAULTS_SCRIPT], env=env, capture_output=True, text=True,
                         timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr[-2000:]
    plain, tuned, applied = out.stdout.split()
    assert applied == "True"
    assert float(plain) > 20, f"the control shows no page faults ({plain} per design): the test proves nothing"
    assert float(tuned) < 5, f"{tuned} minor page faults per design on the worker path"
