"""Threads: one operator shared by concurrent calls gives the serial results bit for bit; an
array in use by a call that released the GIL (``out=`` written, x read) makes a colliding call
raise ValueError ("another thread"), never a PanicException; and long analyses
(``asymptotics``) release the GIL.

References: the serial results of the same calls (bit for bit). The GIL test finds, without
timing, whether another thread runs while the call is under way.
"""

import cmath
import sys
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import lambdacirc as lc
from cases import LC, _xcall, rng_for, wellcond_row
from reference import crandn


# ---------------------------------------------------------------------------------------
# concurrent calls on one operator
# ---------------------------------------------------------------------------------------


THREAD_CASES = [(16, 1j), (64, cmath.exp(0.7j)), (257, 1e-8), (1000, 1e12), (4096, -1.0)]


@pytest.mark.parametrize("n,lam", THREAD_CASES, ids=[f"n{n}" for n, _ in THREAD_CASES])
def test_thread_safety_bit_identical(n, lam):
    # One operator shared by 4 threads over 64 calls (mixed kinds, single and batched so that
    # some calls release the GIL) must give exactly the serial results.
    rng = rng_for("threads", n, lam)
    op = LC(wellcond_row(rng, n, lam), lam=lam)
    kinds = ["matmul", "rmatvec", "matvec", "solve"]  # (x @ op is covered elsewhere)
    jobs = []
    for i in range(64):
        x = crandn(rng, n) if i % 3 else crandn(rng, 4, n)
        jobs.append((kinds[i % 4], x))

    def run(job):
        return _xcall(op, *job)

    serial = [run(j) for j in jobs]
    with ThreadPoolExecutor(4) as ex:
        parallel = list(ex.map(run, jobs))
    again = [run(j) for j in jobs]
    for s, p, a in zip(serial, parallel, again):
        np.testing.assert_array_equal(p, s)
        np.testing.assert_array_equal(a, s)


# ---------------------------------------------------------------------------------------
# arrays borrowed by a call that released the GIL
# ---------------------------------------------------------------------------------------


def test_arrays_in_use_by_another_thread_raise_value_error():
    # Thread A writes y through out= with the GIL released (N = 2^16 ≥ the release
    # threshold) and reads x. Meanwhile this thread reads y (all of it, and 64 entries of it),
    # writes into y, and writes into x.
    # Each call that collides with A must raise ValueError (reading y raised pyo3's
    # PanicException, from an unwrap in rust-numpy's borrow check); a 1 ms product in A leaves
    # this thread hundreds of chances to collide, so every kind must collide at least once.
    n = 1 << 16
    rng = np.random.default_rng(13)
    op = LC(crandn(rng, n), lam=-1)
    x, y = crandn(rng, n), np.empty(n, complex)
    z = op.solve(x)  # op @ z ≈ x: a write into x that does not collide leaves x about as it was
    done = threading.Event()

    def writer():
        try:
            for _ in range(300):
                op.matvec(x, out=y)
        finally:
            done.set()

    small = LC(crandn(rng, 64), lam=-1)
    calls = {
        "read y": lambda: op @ y,
        # A small read holds the GIL throughout and would skip the borrow tracking, but not
        # while a call writes with the GIL released.
        "read part of y": lambda: small @ y[:64],
        "write y": lambda: op.matvec(x, out=y),
        "write x": lambda: op.matvec(z, out=x),
    }
    collided = dict.fromkeys(calls, 0)
    t = threading.Thread(target=writer)
    t.start()
    while not done.is_set():
        for what, call in calls.items():
            try:
                call()
            except ValueError as e:
                assert "another thread" in str(e), str(e)
                collided[what] += 1
    t.join()
    assert all(collided.values()), collided
    # Free again: the same call gives the serial result, bit for bit.
    op.matvec(x, out=y)
    assert np.array_equal(y, op @ x)


# ---------------------------------------------------------------------------------------
# the GIL released by long analyses
# ---------------------------------------------------------------------------------------


def test_asymptotics_releases_the_gil():
    # With the switch interval set beyond any call, a thread holding the GIL never hands it
    # over on request: the main thread, woken by the worker just before its asymptotics call
    # at N = 2^17 (≈ 0.2 s), runs again only when the worker releases the GIL. It finds the
    # call still running if the call released it, and finished if the call held it.
    n = 2**17
    op = lc.presets.darboux(n, 1)
    p0 = np.random.default_rng(0).standard_normal(n) + 0j
    lc.asymptotics(op, p0=p0, time="discrete")  # warm (plans, modal basis)
    about_to_call = threading.Event()
    state = {"returned": False}

    def work():
        about_to_call.set()
        lc.asymptotics(op, p0=p0, time="discrete")
        state["returned"] = True

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e3)
    try:
        th = threading.Thread(target=work)
        th.start()
        about_to_call.wait()
        returned_when_woken = state["returned"]
        th.join()
    finally:
        sys.setswitchinterval(interval)
    assert state["returned"]
    assert not returned_when_woken, "asymptotics held the GIL for the whole call"
