"""The cheaper way into and out of the core changes nothing: the worker threads of
``_core`` are reused from call to call (also after a panic, and not across a ``fork``), and
:func:`alphacontours.alpha_contours` passes the caller's arrays to the core without copying
them first, leaving them untouched.
"""

from __future__ import annotations

import os
import time

import numpy as np
import pytest

import alphacontours as ac
from alphacontours import _core
from alphacontours.errors import AlphaContoursError


def ring(n: int = 60, r: float = 10.0, x0: float = 0.0) -> np.ndarray:
    t = np.linspace(0, 2 * np.pi, n)
    return np.c_[x0 + r * np.cos(t), r * np.sin(t)]


def sketch() -> list[np.ndarray]:
    return [ring(), ring(40, 4.0, 25.0), np.array([[12.0, 0.0], [21.0, 0.0]])]


def threads() -> set[str]:
    """The ids of this process's threads (Linux: the entries of /proc/self/task)."""
    return set(os.listdir("/proc/self/task"))


def workers() -> set[str]:
    """The ids of the core's worker threads ("alphacontours-worker", cut to 15 bytes)."""
    out = set()
    for tid in threads():
        try:
            with open(f"/proc/self/task/{tid}/comm") as f:
                if f.read().startswith("alphacontours-w"):
                    out.add(tid)
        except OSError:  # the thread has just exited
            pass
    return out


linux_only = pytest.mark.skipif(
    not os.path.isdir("/proc/self/task"), reason="counts threads in /proc/self/task"
)


@linux_only
def test_calls_reuse_one_worker_thread() -> None:
    curves = sketch()
    first = ac.alpha_contours(curves, alpha=6.0, preprocess=False)
    before, idle = threads(), workers()
    assert len(idle) >= 1  # the call's worker waits for the next one
    for _ in range(8):
        s = ac.alpha_contours(curves, alpha=6.0, preprocess=False)
        assert s.area == first.area
        _core.automatic_alpha(curves)
    # every call found the previous call's worker idle: no thread was started or ended
    assert threads() == before
    assert workers() == idle


@linux_only
def test_a_panic_keeps_the_worker_usable() -> None:
    curves = sketch()
    area = ac.alpha_contours(curves, alpha=6.0, preprocess=False).area
    before = threads()
    for _ in range(3):
        with pytest.raises(AlphaContoursError, match="boom"):
            _core._panic_for_tests("boom")
        assert ac.alpha_contours(curves, alpha=6.0, preprocess=False).area == area
    assert threads() == before
    assert workers()


@pytest.mark.skipif(not hasattr(os, "fork"), reason="os.fork is POSIX only")
def test_a_forked_child_starts_its_own_worker() -> None:
    # The parent's idle worker does not exist in the child: the child must not hand its
    # call to it (it would wait forever) but start a thread of its own.
    curves = sketch()
    area = ac.alpha_contours(curves, alpha=6.0, preprocess=False).area
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child reports through the pipe
        code = 1
        try:
            a = ac.alpha_contours(curves, alpha=6.0, preprocess=False).area
            b = ac.alpha_contours(curves, alpha=6.0, preprocess=False).area
            os.write(w, repr((a, b)).encode())
            code = 0
        finally:
            os._exit(code)
    os.close(w)
    deadline = time.monotonic() + 120
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() > deadline:
            os.kill(pid, 9)
            os.waitpid(pid, 0)
            pytest.fail("the forked child's call did not return")
        time.sleep(0.05)
    out = os.read(r, 1000).decode()
    os.close(r)
    assert os.waitstatus_to_exitcode(status) == 0
    assert out == repr((area, area))


def test_arrays_are_passed_without_changing_them() -> None:
    curves = sketch()
    copies = [c.copy() for c in curves]
    from_arrays = ac.alpha_contours(curves, alpha=6.0, preprocess=False)
    from_sketch = ac.alpha_contours(ac.Sketch.from_polylines(copies), alpha=6.0, preprocess=False)
    for c, d in zip(curves, copies):
        assert np.array_equal(c, d)
    assert from_arrays.area == from_sketch.area
    assert len(from_arrays.contours) == len(from_sketch.contours)
    for a, b in zip(from_arrays.contours, from_sketch.contours):
        assert a.kind == b.kind and np.array_equal(a.points, b.points)
    # the result owns its strokes: not the caller's arrays
    assert all(not np.shares_memory(s, c) for s in from_arrays.strokes for c in curves)


def test_strided_and_list_strokes_give_the_same_shape() -> None:
    curves = sketch()
    wide = [np.repeat(c, 2, axis=1) for c in curves]  # columns x x y y
    strided = [w[:, ::2] for w in wide]  # not C-contiguous
    assert not strided[0].flags["C_CONTIGUOUS"]
    ref = ac.alpha_contours(curves, alpha=6.0, preprocess=False)
    for variant in (strided, [c.tolist() for c in curves]):
        s = ac.alpha_contours(variant, alpha=6.0, preprocess=False)
        assert s.area == ref.area
        for a, b in zip(s.contours, ref.contours):
            assert np.array_equal(a.points, b.points)


def test_contour_and_stroke_arrays_are_plain_float_arrays() -> None:
    s = ac.alpha_contours(sketch(), alpha=6.0, preprocess=False)
    for a in [c.points for c in s.contours] + s.strokes:
        assert a.dtype == np.float64 and a.ndim == 2 and a.shape[1] == 2
        assert a.flags["C_CONTIGUOUS"] and a.flags["WRITEABLE"]
    before = [b.copy() for b in s.strokes[1:]]
    s.strokes[0][0, 0] += 1.0  # each array owns its samples
    assert all(np.array_equal(b, c) for b, c in zip(s.strokes[1:], before))
