"""Issue 10, items 6-9: outputs survive faults (disk full, read-only, signals, killed workers),
existing outputs are not overwritten silently, results carry a checksum, and the exit codes
of docs/cli.md are the code's."""

from __future__ import annotations

import errno
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import pyvbi.errors as errors_module
from pyvbi.cli import EXIT_INTERRUPTED, EXIT_TERMINATED, main
from pyvbi.results import atomic_write, write_outputs

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "examples" / "paper_2d.toml"
SRC = str(ROOT / "src")
ENV = {**os.environ, "PYTHONPATH": SRC, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
       "MPLBACKEND": "Agg"}

SMALL = PAPER.read_text().replace("elements_per_span = 30 ", "elements_per_span = 10 ").replace(
    "dt = 0.001 ", "dt = 0.002 ")
LONG = PAPER.read_text().replace("dt = 0.001 ", "dt = 0.0001").replace(
    "elements_per_span = 30 ", "elements_per_span = 300").replace(
    "free_vibration_time = 0.0", "free_vibration_time = 200.0")  # 2e6 steps of a 600-DOF beam: far over 4 s


def _model(tmp_path: Path, text: str = SMALL) -> Path:
    p = tmp_path / "m.toml"
    p.write_text(text)
    return p


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp") or p.suffix in (".nc", ".json"))


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    return lines[0]


# ------------------------------------------------------------------- item 6: disk full, read-only
@pytest.mark.parametrize("fail_on", [0, 1])  # the netCDF, or the summary after the netCDF
def test_disk_full_leaves_no_output_and_one_line(tmp_path, capsys, monkeypatch, fail_on):
    import pyvbi.results as results
    real, calls = results._write_bytes, []

    def full(tmp, data):
        calls.append(tmp)
        if len(calls) - 1 == fail_on:
            raise OSError(errno.ENOSPC, "No space left on device")
        real(tmp, data)

    monkeypatch.setattr(results, "_write_bytes", full)
    out = tmp_path / "out"
    out.mkdir()
    code = main(["run", str(_model(tmp_path)), "-o", str(out / "r.nc"), "--summary-json", str(out / "s.json"), "-q"])
    line = _one_line(capsys.readouterr().err)
    assert code == 4 and "disk full while writing" in line
    assert _leftovers(out) == []  # neither file, no temporary file: all or nothing


@pytest.fixture(scope="module")
def paper_result():
    import pyvbi
    return pyvbi.solve(pyvbi.load_model(PAPER))


def test_large_result_is_streamed_to_the_same_file(tmp_path, monkeypatch, paper_result):
    """Over STREAM_BYTES a Result is written by HDF5 straight to the temporary file: the same
    variables, attributes and checksum as the in-memory path, read back by xarray."""
    import xarray as xr

    import pyvbi.results as results
    small = results.netcdf_payload(paper_result)
    assert isinstance(small, bytes)  # the paper case is below the threshold
    (tmp_path / "mem.nc").write_bytes(small)
    monkeypatch.setattr(results, "STREAM_BYTES", 0)
    writer = results.netcdf_payload(paper_result)
    assert callable(writer)
    monkeypatch.setattr(results, "_write_bytes", None)  # the streamed path never serialises bytes
    paper_result.save(tmp_path / "streamed.nc")
    with xr.open_dataset(tmp_path / "mem.nc", engine="h5netcdf") as a, \
            xr.open_dataset(tmp_path / "streamed.nc", engine="h5netcdf") as b:
        xr.testing.assert_identical(a.load(), b.load())
        results.verify_checksum(b, "streamed.nc")
        assert b.attrs[results.CHECKSUM_ATTR] == a.attrs[results.CHECKSUM_ATTR]
    assert _leftovers(tmp_path) == ["mem.nc", "streamed.nc"]


def test_streamed_write_checks_the_free_space_first(tmp_path, monkeypatch, paper_result):
    import shutil

    import pyvbi.results as results
    monkeypatch.setattr(results, "STREAM_BYTES", 0)
    monkeypatch.setattr(results.shutil, "disk_usage", lambda p: shutil._ntuple_diskusage(10**9, 10**9 - 1000, 1000))
    with pytest.raises(errors_module.OutputError, match="disk full while writing .*r.nc"):
        paper_result.save(tmp_path / "r.nc")
    assert _leftovers(tmp_path) == []


def test_streamed_write_to_a_real_full_disk(tmp_path, tmpfs, monkeypatch, paper_result):
    import pyvbi.results as results
    disk = tmpfs("full", "size=64k")
    monkeypatch.setattr(results, "STREAM_BYTES", 0)
    with pytest.raises(errors_module.OutputError, match="disk full while writing"):
        paper_result.save(disk / "r.nc")
    assert list(disk.iterdir()) == []


def test_second_rename_failure_rolls_back_the_first(tmp_path, monkeypatch):
    import pyvbi.results as results
    real = results._publish

    def publish(tmp, path):
        if path.name == "b.json":
            raise OSError(errno.EIO, "Input/output error")
        real(tmp, path)

    monkeypatch.setattr(results, "_publish", publish)
    with pytest.raises(errors_module.OutputError, match="could not write .*b.json.*Input/output error"):
        write_outputs({tmp_path / "a.nc": b"a", tmp_path / "b.json": b"b"})
    assert list(tmp_path.iterdir()) == []


def _mount_tmpfs(path: Path, options: str) -> bool:
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True)
    return r.returncode == 0


@pytest.fixture
def tmpfs(tmp_path):
    mounted = []

    def make(name: str, options: str) -> Path:
        p = tmp_path / name
        if not _mount_tmpfs(p, options):
            pytest.skip("mounting a tmpfs is not permitted here")
        mounted.append(p)
        return p
    yield make
    for p in mounted:
        subprocess.run(["umount", str(p)], capture_output=True)


def test_real_full_disk_small_tmpfs(tmp_path, tmpfs):
    disk = tmpfs("full", "size=64k")
    r = subprocess.run([sys.executable, "-m", "pyvbi.cli", "run", str(_model(tmp_path, PAPER.read_text())), "-o",
                        str(disk / "r.nc"), "--summary-json", str(disk / "s.json"), "-q"],
                       capture_output=True, text=True, env=ENV, timeout=300)
    assert r.returncode == 4, (r.returncode, r.stderr)  # not 139 (segfault), not 1
    assert "disk full while writing" in _one_line(r.stderr)
    assert list(disk.iterdir()) == []


def test_read_only_folder_is_refused_before_solving(tmp_path, tmpfs, capsys, monkeypatch):
    ro = tmpfs("ro", "ro,size=64k")

    def never(*a, **k):
        raise AssertionError("solved before checking the output folder")

    monkeypatch.setattr("pyvbi.commands.run._solve", never)
    code = main(["run", str(_model(tmp_path)), "-o", str(ro / "r.nc"), "-q"])
    line = _one_line(capsys.readouterr().err)
    assert code == 4 and "is not writable" in line and "Read-only file system" in line


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
def test_interrupt_while_writing_removes_the_temporary_file(tmp_path, exc):
    def writer(tmp):
        Path(tmp).write_bytes(b"partial")
        raise exc()

    with pytest.raises(exc):
        atomic_write(tmp_path / "r.nc", writer)
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------- item 7: signals
def _run_and_signal(args: list[str], sig: int, wait_for=None, delay: float = 4.0, cwd=None):
    # as from a terminal: Ctrl-C not ignored (a shell starts background jobs with SIGINT ignored,
    # and a child inherits that, so Python would never raise KeyboardInterrupt)
    p = subprocess.Popen([sys.executable, "-m", "pyvbi.cli", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=ENV, cwd=cwd,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    t0 = time.monotonic()
    while time.monotonic() - t0 < 120:
        if p.poll() is not None:
            break
        if (wait_for() if wait_for else time.monotonic() - t0 > delay):
            p.send_signal(sig)
            break
        time.sleep(0.1)
    out, err = p.communicate(timeout=120)
    return p.returncode, err


@pytest.mark.parametrize(("sig", "code", "text"), [(signal.SIGINT, EXIT_INTERRUPTED, "interrupted (Ctrl-C)"),
                                                   (signal.SIGTERM, EXIT_TERMINATED, "terminated (SIGTERM)")])
def test_signal_during_run_exits_with_its_code_and_leaves_nothing(tmp_path, sig, code, text):
    out = tmp_path / "out"
    out.mkdir()
    rc, err = _run_and_signal(["run", str(_model(tmp_path, LONG)), "-o", str(out / "r.nc"), "--summary-json",
                               str(out / "s.json"), "-q"], sig)
    assert rc == code, err
    assert text in _one_line(err)
    assert _leftovers(out) == []


SLOW_CASE = SMALL.replace("dt = 0.002 ", "dt = 0.0002").replace("free_vibration_time = 0.0",
                                                                 "free_vibration_time = 4.0")


def _sweep_args(tmp_path: Path, scheduler: str, speeds: str = "10:60:5", text: str = SMALL) -> list[str]:
    return ["sweep", str(_model(tmp_path, text)), "--speeds", speeds, "--scheduler", scheduler, "--workers", "2",
            "-o", str(tmp_path / "sw"), "-q"]


def _done(tmp_path: Path) -> int:
    m = tmp_path / "sw" / "manifest.jsonl"
    return len(m.read_text().splitlines()) if m.exists() else 0


def test_ctrl_c_during_sweep_says_how_to_resume_and_resumes(tmp_path):
    args = _sweep_args(tmp_path, "synchronous", text=SLOW_CASE)
    rc, err = _run_and_signal(args, signal.SIGINT, wait_for=lambda: _done(tmp_path) >= 2)
    assert rc == EXIT_INTERRUPTED, err
    line = _one_line(err)
    assert "rerun the same command to resume" in line
    assert not (tmp_path / "sw" / ".lock").exists()
    kept = _done(tmp_path)
    assert 2 <= kept < 11
    assert main(args + ["--summary-json", str(tmp_path / "s.json")]) == 0
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["reused"] == kept and s["recomputed"] == 11 - kept and s["failed"] == []


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(x) for x in text.split()]


def test_killed_worker_stops_the_sweep_cleanly_and_it_resumes(tmp_path):
    args = _sweep_args(tmp_path, "processes", text=SLOW_CASE)
    p = subprocess.Popen([sys.executable, "-m", "pyvbi.cli", *args], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=ENV)
    killed = None
    t0 = time.monotonic()
    while time.monotonic() - t0 < 180 and p.poll() is None and killed is None:
        if _done(tmp_path) >= 1:
            # the pool's workers (the resource tracker is not a worker: it runs no case)
            workers = [c for c in _children(p.pid)
                       if b"resource_tracker" not in Path(f"/proc/{c}/cmdline").read_bytes()]
            if workers:
                killed = workers[0]
                os.kill(killed, signal.SIGKILL)
        time.sleep(0.05)
    _, err = p.communicate(timeout=180)
    if killed is None:
        pytest.skip("the sweep finished before a worker could be killed")
    assert p.returncode == 5, err
    line = _one_line(err)
    assert "worker process died" in line and "rerun to resume" in line
    assert "__main__" not in line  # the script hint does not apply to the CLI
    assert not (tmp_path / "sw" / ".lock").exists()
    assert main(args + ["--summary-json", str(tmp_path / "s.json")]) == 0
    assert json.loads((tmp_path / "s.json").read_text())["failed"] == []


# ------------------------------------------------------------------- item 8: overwrite, lock, extras
def test_existing_output_is_refused_unless_overwrite(tmp_path, capsys):
    model, out = _model(tmp_path), tmp_path / "r.nc"
    out.write_bytes(b"keep me")
    assert main(["run", str(model), "-o", str(out), "-q"]) == 4
    assert "already exists: pass --overwrite" in _one_line(capsys.readouterr().err)
    assert out.read_bytes() == b"keep me"
    assert main(["run", str(model), "-o", str(out), "-q", "--overwrite"]) == 0
    assert out.read_bytes()[:4] == b"\x89HDF"


def test_sweep_removes_its_lock_and_a_missing_extra_leaves_nothing(tmp_path, capsys, monkeypatch):
    assert main(_sweep_args(tmp_path, "synchronous", "10,20")) == 0
    assert (tmp_path / "sw" / "sweep.nc").is_file() and not (tmp_path / "sw" / ".lock").exists()
    monkeypatch.setitem(sys.modules, "dask.distributed", None)  # import fails as if not installed
    args = _sweep_args(tmp_path, "dask", "10,20")
    args[args.index("-o") + 1] = str(tmp_path / "sw2")
    code = main(args)
    line = _one_line(capsys.readouterr().err)
    assert code == errors_module.MissingExtraError.exit_code == 2 and "pip install 'pyvbi[sweep]'" in line
    assert not (tmp_path / "sw2").exists()


# ------------------------------------------------------------------- item 9: checksum
def test_corrupted_result_is_refused_by_plot(tmp_path, capsys):
    import h5py
    out = tmp_path / "r.nc"
    assert main(["run", str(_model(tmp_path)), "-o", str(out), "-q"]) == 0
    figs = tmp_path / "figs"
    figs.mkdir()
    assert main(["plot", str(out), "-d", str(figs)]) == 0
    capsys.readouterr()
    with h5py.File(out, "r+") as f:  # a valid HDF5 file whose values changed (a flipped bit, a bad copy)
        d = f["bridge_displacement"]
        v = d[...]
        v[len(v) // 2, 0] *= 1.0000001
        d[...] = v
    assert main(["plot", str(out), "-d", str(tmp_path)]) == 4
    assert "is corrupted" in _one_line(capsys.readouterr().err)
    out.write_bytes(out.read_bytes()[:2000])  # truncated
    assert main(["plot", str(out), "-d", str(tmp_path)]) == 4
    assert "could not read" in _one_line(capsys.readouterr().err)


def test_checksum_changes_with_any_value():
    import xarray as xr

    from pyvbi.results import dataset_checksum
    ds = xr.Dataset({"a": ("t", np.arange(4.0))}, coords={"t": np.arange(4)})
    c0 = dataset_checksum(ds)
    assert c0 == dataset_checksum(ds.copy(deep=True))
    ds2 = ds.copy(deep=True)
    ds2["a"][2] = np.nextafter(2.0, 3.0)
    assert dataset_checksum(ds2) != c0


# ------------------------------------------------------------------- the exit-code table
def test_docs_exit_code_table_is_the_code():
    text = (ROOT / "docs" / "cli.md").read_text()
    table = text[text.index("| code | class | when |"):].split("\n\n")[0]
    rows = {}
    for line in table.splitlines()[2:]:
        code, classes = (c.strip() for c in line.strip("|").split("|")[:2])
        rows[int(code)] = set(re.findall(r"`(\w+)`", classes))
    classes = {name: obj for name, obj in vars(errors_module).items()
               if isinstance(obj, type) and issubclass(obj, errors_module.PyvbiError)}
    for name, cls in classes.items():
        listed = [c for c, names in rows.items() if name in names]
        assert listed, f"{name} is missing from the docs/cli.md exit-code table"
        assert listed == [cls.exit_code], (name, listed, cls.exit_code)
    assert {EXIT_INTERRUPTED, EXIT_TERMINATED} <= set(rows)
    assert set(rows) == {0, EXIT_INTERRUPTED, EXIT_TERMINATED} | {c.exit_code for c in classes.values()}
