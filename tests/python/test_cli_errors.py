"""The CLI's error contract: a bad argument is a usage error (exit 2) that names
the argument, decided before any work; never a traceback, never a hang. I/O errors exit 3 with
one line, Ctrl-C exits 130 quietly, a disagreeing prediction keeps exit 1.

A case that would hang or take the machine's memory if its check were missing runs
``python -m lambdacirc`` in a subprocess with a timeout (a hang fails the test instead of
stalling the suite) and an address-space limit (a runaway allocation fails fast with
MemoryError instead); the others call ``cli.main`` in-process, which returns the same exit code
and writes the same stderr without starting an interpreter per case.
"""

import errno
import os
import re
import select
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import lambdacirc as lc
from lambdacirc import cli
from lambdacirc._parse import parse_complex
from lambdacirc.cli import _budget
from lambdacirc.cli._simulate import write_npz

# The address-space limit of every child: room for python, numpy, matplotlib and a legitimate
# run, while a runaway allocation fails early.
AS_LIMIT = 4 << 30
# A usage error is decided before any work (only the imports come first), so a case that
# reaches this is a hang (such as evaluating --lam '9**9**9').
TIMEOUT = 60


def _limit_memory():
    """The child's preexec: its address space capped, and SIGINT at its default action. A
    suite started from a background job inherits SIGINT ignored (POSIX shells ignore it for
    asynchronous commands), and Python installs no KeyboardInterrupt handler for an ignored
    signal, so the Ctrl-C tests would see the signal lost rather than the CLI's handling."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (AS_LIMIT, AS_LIMIT))
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _env():
    return dict(os.environ, MPLBACKEND="Agg", OPENBLAS_NUM_THREADS="1")


def run_cli(args, cwd, timeout=TIMEOUT):
    """``python -m lambdacirc *args`` in ``cwd``; returns the CompletedProcess (a timeout
    raises TimeoutExpired, which fails the test)."""
    return subprocess.run([sys.executable, "-m", "lambdacirc", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=timeout, env=_env(),
                          preexec_fn=_limit_memory)


def run_in_process(args, cwd, monkeypatch, capsys):
    """``cli.main(args)`` in ``cwd``: (exit code, stderr). An exception escaping main (a
    traceback in the console script) fails the test."""
    monkeypatch.chdir(cwd)
    capsys.readouterr()
    try:
        code = cli.main([str(a) for a in args])
    except SystemExit as exc:
        code = exc.code
    return code, capsys.readouterr().err


@pytest.fixture
def workdir(tmp_path):
    """A scratch directory with a regular file ``afile`` (paths under it cannot exist)."""
    (tmp_path / "afile").write_text("not a directory\n")
    return tmp_path


def _as_float_text(v):
    try:
        return f"{float(v):g}"
    except ValueError:
        return v


# Cases whose missing check would hang or allocate beyond any machine (subprocess).
HAZARD_CASES = [
    # --lam: powers that hang or take gigabytes unless bounded before they are computed
    (["simulate", "--lam", "9**9**9"], "--lam"),
    (["simulate", "--lam", "10**10**10"], "--lam"),
    (["simulate", "--lam", "2**2**40"], "--lam"),
    (["spectrum", "--row", "1,2**2**40"], "--row"),
    # sizes
    (["simulate", "--out", "x.png", "--dpi", "6000"], "--dpi"),  # > 65535 pixels a side
    (["simulate", "--time", "continuous", "--t-end", "1e300"], "--t-end"),
    (["simulate", "--steps", "1000000000"], "--steps"),  # 112 GB of trajectory
    (["simulate", "--steps", "1000000", "--out", "x.gif"], "--steps"),  # 381 GiB of GIF frames
    (["spectrum", "--n", "100000000000"], "--n"),
]

# Cases whose missing check would give a wrong or late answer, not a hang (in-process).
USAGE_CASES = [
    # output paths
    (["simulate", "--out", "/nonexistent/dir/x.csv"], "--out"),
    (["simulate", "--out", "afile/x.png"], "--out"),
    # counts
    (["simulate", "--out", "x.gif", "--fps", "0"], "--fps"),
    (["simulate", "--out", "x.gif", "--fps", "-5"], "--fps"),
    (["simulate", "--out", "x.gif", "--fps", "101"], "--fps"),  # GIF delays: 1/100 s
    (["simulate", "--out", "x.png", "--dpi", "0"], "--dpi"),
    (["simulate", "--out", "x.png", "--dpi", "-1"], "--dpi"),
    # a trajectory that leaves the double range
    (["simulate", "--preset", "centroid_gathering", "--alpha", "1e308"], "--alpha"),
    # phase map: paths, format (failed only after the whole grid), ranges
    (["phase-map", "--out", "/nonexistent/x.png"], "--out"),
    (["phase-map", "--json", "/nonexistent/x.json"], "--json"),
    (["phase-map", "--out", "x.txt"], "--out"),
    (["phase-map", "--preset", "centroid_gathering", "--alpha", "nan"], "--alpha"),
    (["phase-map", "--connect-timeout", "0"], "--connect-timeout"),
    (["phase-map", "--re-min", "1e308", "--re-max", "1e308"], "--re-min"),
    (["phase-map", "--im-min", "0", "--im-max", "0"], "--im-min"),  # an empty range
    (["phase-map", "--re-min", "1", "--re-max", "0"], "--re-min"),  # inverted
    (["phase-map", "--re-min=-1e308", "--re-max=1e308"], "--re-min"),  # width overflows
    # figures
    (["figures", "--out", "afile/sub"], "--out"),
    (["figures", "--alpha", "5", "--out", "figs"], "--alpha"),  # overflows at 1000 steps
]


def _check_usage_error(argv, arg, code, stderr, workdir):
    assert "Traceback" not in stderr, stderr
    assert code == 2, (code, stderr)
    last = stderr.strip().splitlines()[-1]
    assert "error:" in last and arg in last, last
    # the message shows the offending value (as given, or as the float it parses to)
    values = [v for v in argv[1:] if not v.startswith("--")] or [argv[1].split("=")[1]]
    assert any(v in last or _as_float_text(v) in last for v in values), last
    # nothing was written: the error came before the work
    assert sorted(p.name for p in workdir.iterdir()) == ["afile"]


@pytest.mark.parametrize("argv,arg", HAZARD_CASES, ids=[" ".join(a) for a, _ in HAZARD_CASES])
def test_usage_error_before_a_hazard(argv, arg, workdir):
    r = run_cli(argv, workdir)
    _check_usage_error(argv, arg, r.returncode, r.stderr, workdir)


@pytest.mark.parametrize("argv,arg", USAGE_CASES, ids=[" ".join(a) for a, _ in USAGE_CASES])
def test_usage_error(argv, arg, workdir, monkeypatch, capsys):
    code, err = run_in_process(argv, workdir, monkeypatch, capsys)
    _check_usage_error(argv, arg, code, err, workdir)


def test_usage_errors_are_decided_before_work(workdir, monkeypatch, capsys):
    """--out x.txt is a usage error decided before the grid (121 x 121 points) is computed,
    not after it. The grid's computation is replaced by one that fails the test, so the check
    does not depend on timing."""
    from lambdacirc import phase_map

    def no_grid(*args, **kwargs):
        raise AssertionError("the grid was computed before the usage error")

    monkeypatch.setattr(phase_map, "compute", no_grid)
    monkeypatch.chdir(workdir)
    try:
        code = cli.main(["phase-map", "--out", "x.txt"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2, capsys.readouterr().err
    assert "x.txt" in capsys.readouterr().err
    assert run_cli(["phase-map", "--out", "x.txt"], workdir).returncode == 2


@pytest.mark.parametrize("ext", ["csv", "npz", "png"])
def test_disk_full_is_one_line_exit_3(ext, tmp_path, monkeypatch, capsys):
    """An I/O error while writing (here /dev/full: ENOSPC) is one line on stderr, exit 3."""
    if not os.path.exists("/dev/full"):
        pytest.skip("needs /dev/full")
    out = tmp_path / f"run.{ext}"
    os.symlink("/dev/full", out)
    code, err = run_in_process(["simulate", "--steps", 5, "--out", out.name], tmp_path,
                               monkeypatch, capsys)
    assert code == cli.EXIT_IO == 3, (code, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "No space left on device" in lines[0] and out.name in lines[0], lines


def test_ctrl_c_exits_130_quietly(tmp_path):
    """SIGINT during a long run (a 2000 x 2000 phase map, far longer than the test): exit 130,
    no traceback, at most one short line besides the progress bar. stderr is a terminal so the
    progress bar shows when the run has started."""
    pty = pytest.importorskip("pty")
    master, slave = pty.openpty()
    p = subprocess.Popen([sys.executable, "-m", "lambdacirc", "phase-map", "--res", "2000",
                          "--out", "", "--json", "grid.json"],
                         cwd=tmp_path, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=slave, env=_env(), preexec_fn=_limit_memory)
    os.close(slave)
    buf = b""

    def read_some(timeout):
        nonlocal buf
        r, _, _ = select.select([master], [], [], timeout)
        if not r:
            return False
        try:
            chunk = os.read(master, 4096)
        except OSError:  # EIO: the child closed the terminal
            return False
        buf += chunk
        return bool(chunk)

    try:
        deadline = time.monotonic() + TIMEOUT
        while b"phase map" not in buf:
            assert time.monotonic() < deadline, f"the run did not start: {buf!r}"
            read_some(deadline - time.monotonic())
        time.sleep(0.2)
        p.send_signal(signal.SIGINT)
        code = p.wait(timeout=TIMEOUT)
        while read_some(1.0):
            pass
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
    text = buf.decode(errors="replace")
    assert "Traceback" not in text and "KeyboardInterrupt" not in text, text
    assert code == cli.EXIT_INTERRUPTED == 130, (code, text)
    others = [ln for ln in re.split(r"[\r\n]+", text) if ln.strip() and "phase map" not in ln]
    assert len(others) <= 1 and all(len(ln) <= 80 for ln in others), others
    assert not (tmp_path / "grid.json").exists()


def test_help_lists_every_exit_code():
    r = subprocess.run([sys.executable, "-m", "lambdacirc", "--help"], capture_output=True,
                       text=True, timeout=TIMEOUT, env=_env())
    assert r.returncode == 0
    epilog = r.stdout[r.stdout.index("exit status:"):]
    for code, word in [(0, "success"), (1, "disagrees"), (2, "usage error"), (3, "I/O error"),
                       (4, "out of memory"), (130, "interrupted")]:
        assert re.search(rf"^\s+{code}\s+.*{word}", epilog, re.M), (code, epilog)


# ------------------------------------------------------------------------ in-process checks


@pytest.mark.parametrize("text", ["1e999", "nan", "-1e999j", "1+1e400i"])
def test_parse_complex_refuses_non_finite(text):
    """A plain number beyond the double range is refused (complex("1e999") is inf, which the
    plain-number path must not return)."""
    with pytest.raises(ValueError, match="not finite"):
        parse_complex(text)


def test_parse_complex_bounds_its_text():
    """At most MAX_NUMBER_CHARS characters: the parse tree and its evaluation stay small."""
    with pytest.raises(ValueError, match="characters"):
        parse_complex("1+" * 600 + "1")
    assert parse_complex("1+" * 400 + "1") == 401


def test_parse_complex_bounds_keep_valid_values():
    assert parse_complex("2**1023") == 2.0 ** 1023
    assert parse_complex("(-2)**1023") == -(2.0 ** 1023)
    assert parse_complex("1**10**300") == 1
    assert parse_complex("2**-5000") == 0
    assert parse_complex("-" * 400 + "1") == 1
    assert parse_complex("(1e308+1e308j)**0.5") == pytest.approx((1e308 + 1e308j) ** 0.5)


def test_size_rule_is_memory_budget(tmp_path, monkeypatch, capsys):
    """The size rule: a run is refused exactly when the bytes it holds exceed memory_budget().
    simulate to .npz holds (steps + 1)·(16·N + 8) bytes (trajectory and times)."""
    n = 7
    per_frame = 16 * n + 8
    monkeypatch.setattr(_budget, "memory_budget", lambda: 1000 * per_frame)
    out = tmp_path / "r.npz"
    with pytest.raises(SystemExit) as exc:
        cli.main(["simulate", "--steps", "1000", "--out", str(out)])  # 1001 frames
    assert exc.value.code == 2
    assert "--steps 1000" in capsys.readouterr().err and not out.exists()
    assert cli.main(["simulate", "--steps", "999", "--out", str(out)]) == 0  # 1000 frames
    assert out.exists()


def test_positions_must_be_finite(tmp_path):
    """A non-finite initial position is a usage error naming --positions and its line (it used
    to reach the core, whose error is reported after the run started)."""
    (tmp_path / "p0.csv").write_text("x,y\n0,0\n1,inf\n1,1\n")
    r = run_cli(["simulate", "--positions", "p0.csv", "--steps", 3], tmp_path)
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 2, (r.returncode, r.stderr)
    last = r.stderr.strip().splitlines()[-1]
    assert "--positions" in last and "line 3" in last, last


def test_memory_error_during_run_is_one_line_exit_4(monkeypatch, capsys):
    """A MemoryError the size checks did not foresee (here raised by the core's trajectory)
    is one line on stderr and exit 4, not a traceback with exit 1."""
    def no_memory(*args, **kw):
        raise MemoryError("trajectory needs 112.0 GiB")

    monkeypatch.setattr(lc, "trajectory", no_memory)
    assert cli.main(["simulate", "--steps", "10"]) == 4
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "out of memory" in err[0] and "112.0 GiB" in err[0], err


def _rss_bytes(pid):
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="needs Linux /proc")
def test_ctrl_c_inside_a_long_core_call(tmp_path):
    """SIGINT while the core computes a 1e7-step trajectory (1.1 GiB, one long call): the
    core does not poll for signals, so the CLI must still exit 130 at once, not when the call
    returns. The process is interrupted once its memory shows the trajectory being written
    (400 MB: above the imports and the 80 MB time array, a third of the trajectory's); it
    exited before the call returned when its peak memory stayed below the whole trajectory's."""
    p = subprocess.Popen([sys.executable, "-m", "lambdacirc", "simulate", "--steps", "10000000",
                          "--out", "run.npz"], cwd=tmp_path, stdin=subprocess.DEVNULL,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         env=_env(), preexec_fn=_limit_memory)
    try:
        deadline = time.monotonic() + TIMEOUT
        while p.poll() is None and _rss_bytes(p.pid) < 400e6:
            assert time.monotonic() < deadline, "the trajectory did not start"
            time.sleep(0.02)
        assert p.poll() is None, "the run ended before it could be interrupted"
        p.send_signal(signal.SIGINT)
        # stderr to its end, then the exit status with the child's own resource usage (wait4:
        # its peak RSS, not the other children's); a hang is killed after TIMEOUT
        killer = threading.Timer(TIMEOUT, p.kill)
        killer.start()
        try:
            err = p.stderr.read()
            _, status, usage = os.wait4(p.pid, 0)
        finally:
            killer.cancel()
        p.returncode = os.waitstatus_to_exitcode(status)
    finally:
        if p.returncode is None:
            p.kill()
            p.wait()
    assert "Traceback" not in err, err
    assert p.returncode == 130, (p.returncode, err)
    # Peak RSS (ru_maxrss, KiB) below the 1.12e9-byte trajectory alone: the process exited
    # while the core was still writing it (waiting for the call would have touched all of it).
    assert usage.ru_maxrss * 1024 < 1.0e9, usage.ru_maxrss
    assert not (tmp_path / "run.npz").exists()


@pytest.mark.parametrize("kw", [{"fps": 0}, {"fps": -5}, {"fps": 1000}, {"dpi": 0}])
def test_animate_refuses_non_positive_fps_and_dpi(kw, tmp_path):
    """plot.animate checks fps and dpi before it renders a frame (fps = 0 would otherwise raise
    ZeroDivisionError only after every frame was rendered; above 100 fps a GIF, whose delays
    are hundredths of a second, would play at another speed)."""
    pytest.importorskip("matplotlib")
    import numpy as np

    from lambdacirc import plot

    traj = np.exp(2j * np.pi * np.arange(5) / 5)[None, :] * np.ones((3, 1))
    with pytest.raises(ValueError, match="fps must be in"):
        plot.animate(traj, tmp_path / "a.gif", **kw)
    assert not (tmp_path / "a.gif").exists()


def test_npz_writer_leaves_no_open_zipfile_on_a_full_disk(tmp_path):
    """The .npz writer on a full disk: ENOSPC, and no ZipFile left open to retry the write at
    interpreter exit (numpy's savez leaves one on Python 3.9, whose ZipFile.__del__ then
    prints a traceback after the CLI's message). A good write is np.savez's archive."""
    import gc
    import zipfile

    if not os.path.exists("/dev/full"):
        pytest.skip("needs /dev/full")
    t, pos = np.arange(4.0), np.arange(12).reshape(4, 3) * (1 + 2j)
    full = tmp_path / "full.npz"
    os.symlink("/dev/full", full)
    with pytest.raises(OSError) as e:
        write_npz(str(full), t=t, positions=pos)
    assert e.value.errno == errno.ENOSPC
    del e
    gc.collect()
    assert not [z for z in gc.get_objects() if isinstance(z, zipfile.ZipFile) and z.fp is not None]
    ok = tmp_path / "ok.npz"
    write_npz(str(ok), t=t, positions=pos)
    with np.load(ok) as d:
        assert sorted(d.files) == ["positions", "t"]
        np.testing.assert_array_equal(d["t"], t)
        np.testing.assert_array_equal(d["positions"], pos)
