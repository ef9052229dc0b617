"""The book's kernels forked from a zygote (``_ext/fork_kernels.py``): each is a fresh process
that sees nothing of another kernel, takes interrupts and kills like a kernel jupyter_client
started itself, reports its exit code and CPU time, and starts with the libraries imported."""

from __future__ import annotations

import os
import signal
import sys
import time

import pytest

from squeal.paths import ROOT

sys.path.insert(0, str(ROOT / "_ext"))
try:
    import fork_kernels
    import parallel_read
finally:
    sys.path.pop(0)


class _Config:
    book_fork_kernels = True


@pytest.fixture
def zygote(monkeypatch):
    """A running zygote, as the Sphinx extension starts it (the BLAS thread counts set first,
    as parallel_read does), chosen by jupyter_client through the environment."""
    assert fork_kernels._registered(), (
        "the provisioner's entry point (pyproject.toml) is not installed: run `make setup`")
    for name, value in parallel_read.ONE_THREAD.items():
        monkeypatch.setenv(name, value)
    monkeypatch.setattr(sys, "path", [str(ROOT / "_ext"), *sys.path])  # as Sphinx has it
    fork_kernels.start_zygote(None, _Config())
    assert fork_kernels._factory().default_provisioner_name == fork_kernels.PROVISIONER
    yield fork_kernels._ZYGOTE["process"]
    fork_kernels.stop_zygote()
    assert fork_kernels.ADDRESS_ENV not in os.environ
    assert fork_kernels._factory().default_provisioner_name == "local-provisioner"


def _run(kc, code: str) -> tuple[str, dict]:
    """Execute ``code``; its printed output and the execute reply's content."""
    printed = []

    def keep(msg):
        if msg["msg_type"] == "stream":
            printed.append(msg["content"]["text"])

    reply = kc.execute_interactive(code, timeout=60, output_hook=keep)
    return "".join(printed), reply["content"]


def _start():
    from jupyter_client.manager import start_new_kernel

    return start_new_kernel(kernel_name="python3")


def test_each_kernel_is_a_fresh_fork_that_sees_nothing_of_another(zygote):
    km1, kc1 = _start()
    try:
        assert type(km1.provisioner).__name__ == "ForkedKernelProvisioner"
        out, _ = _run(kc1, "import os, sys, numpy\n"
                           "print(os.getpid(), os.getppid(), 'scipy.stats' in sys.modules)\n"
                           "numpy.left_by_chapter_one = 1\nleft_global = 2")
        pid1, parent1, preloaded = out.split()
        # a child of the zygote, not of this process; scipy was imported before the fork
        assert int(parent1) == zygote.pid and int(pid1) == km1.provisioner.pid
        assert preloaded == "True"
        # its own process group (os.setsid), which jupyter_client signals
        assert os.getpgid(int(pid1)) == int(pid1)
        km2, kc2 = _start()
        try:
            out, _ = _run(kc2, "import os, numpy\nprint(os.getpid(), "
                               "hasattr(numpy, 'left_by_chapter_one'), 'left_global' in dir())")
            pid2, on_module, in_namespace = out.split()
            assert pid2 != pid1
            assert (on_module, in_namespace) == ("False", "False")
        finally:
            kc2.stop_channels()
            km2.shutdown_kernel(now=True)
        # an interrupt reaches the forked kernel (SIGINT to its process group)
        kc1.execute("import time\ntime.sleep(30)")
        time.sleep(1.0)
        t0 = time.perf_counter()
        km1.interrupt_kernel()
        reply = kc1.get_shell_msg(timeout=20)
        assert reply["content"]["status"] == "error"
        assert reply["content"]["ename"] == "KeyboardInterrupt"
        assert time.perf_counter() - t0 < 10
    finally:
        kc1.stop_channels()
        cpu_before = fork_kernels.reaped_kernels_cpu_s()
        km1.shutdown_kernel(now=False)
    # a graceful end: exit code 0 and the kernel's CPU time reported by the zygote
    assert fork_kernels.reaped_kernels_cpu_s() > cpu_before


def test_a_killed_forked_kernel_reports_the_signal(zygote):
    km, kc = _start()
    kc.stop_channels()
    process = km.provisioner.process
    km.shutdown_kernel(now=True)  # SIGKILL
    assert process.returncode == -signal.SIGKILL
    with pytest.raises(ProcessLookupError):
        os.kill(process.pid, 0)  # reaped by the zygote: no zombie left


def test_the_zygote_holds_only_the_preloaded_libraries():
    # nothing of squeal or of a chapter is in the zygote, and it imports what it names
    assert not any(name.split(".")[0] == "squeal" for name in fork_kernels.PRELOAD)
    assert {"ipykernel.kernelapp", "numpy", "scipy.stats",
            "matplotlib.pyplot"} <= set(fork_kernels.PRELOAD)


def test_without_the_zygote_kernels_start_the_usual_way(monkeypatch):
    monkeypatch.delenv(fork_kernels.ADDRESS_ENV, raising=False)
    monkeypatch.setattr(fork_kernels._factory(), "default_provisioner_name",
                        fork_kernels.PROVISIONER)
    monkeypatch.setattr(sys, "path", [str(ROOT / "_ext"), *sys.path])
    km, kc = _start()
    try:
        assert type(km.provisioner).__name__ == "ForkedKernelProvisioner"
        out, _ = _run(kc, "import os, sys\nprint(os.getppid(), 'scipy.stats' in sys.modules)")
        parent, preloaded = out.split()
        assert int(parent) == os.getpid() and preloaded == "False"
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


#: What a chapter could observe of its kernel's state, printed as JSON (the module-level
#: settings of the preloaded libraries, the process's environment, paths, signals, ...).
STATE = r"""
import gc, json, locale, os, signal, sys, threading, warnings
import jinja2, matplotlib, numpy, pandas, pyarrow, scipy.stats
import matplotlib.pyplot as plt
from myst_nb import glue

def name(handler):
    return getattr(handler, "__qualname__", repr(handler))

print(json.dumps({
    "pandas_options": {k: repr(pandas.get_option(k)) for k in
                       pandas._config.config._registered_options},
    "rcParams": {k: repr(v) for k, v in matplotlib.rcParams.items()},
    "backend": matplotlib.get_backend(),
    "numpy": [repr(numpy.get_printoptions()), numpy.geterr()],
    # as a set: the libraries add their filters in the order they are imported, and no two of
    # them match the same warning
    "warnings": sorted(repr(f) for f in warnings.filters),
    "environ": dict(os.environ),
    "cwd": os.getcwd(), "argv": [os.path.basename(sys.argv[0]), len(sys.argv)],
    "path": sys.path, "flags": repr(sys.flags), "recursion": sys.getrecursionlimit(),
    "signals": {s.name: name(signal.getsignal(s)) for s in (signal.SIGINT, signal.SIGTERM,
                signal.SIGCHLD, signal.SIGPIPE, signal.SIGHUP, signal.SIGUSR1)},
    "gc": [gc.isenabled(), gc.get_threshold()],
    "trace": [repr(sys.gettrace()), repr(sys.getprofile()), repr(threading.gettrace())],
    "threads": sorted(t.name for t in threading.enumerate()),
    "locale": locale.setlocale(locale.LC_ALL), "umask": os.umask(0o22),
    "stdio": [type(s).__name__ for s in (sys.stdin, sys.stdout, sys.stderr)],
    "pgid_is_pid": os.getpgid(0) == os.getpid(), "sid_is_pid": os.getsid(0) == os.getpid(),
}))
"""


def _state(monkeypatch, forked: bool) -> dict:
    import json

    from jupyter_client.manager import start_new_kernel

    km, kc = start_new_kernel(kernel_name="python3", cwd=str(ROOT / "chapters"))
    try:
        assert isinstance(km.provisioner.process, fork_kernels.ForkedKernel) == forked
        out, reply = _run(kc, STATE)
        assert reply["status"] == "ok", reply
        (line,) = [line for line in out.splitlines() if line.startswith("{")]
        return json.loads(line)
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def test_a_forked_kernel_is_in_the_state_of_one_started_the_usual_way(zygote, monkeypatch):
    forked = _state(monkeypatch, forked=True)
    # without the zygote's address the provisioner falls back to Popen: the kernels of a build
    # with book_fork_kernels: false, whose environment has neither variable
    saved = {name: os.environ.pop(name) for name in fork_kernels.BUILD_ONLY_ENV}
    try:
        usual = _state(monkeypatch, forked=False)
    finally:
        os.environ.update(saved)
    assert forked.keys() == usual.keys()
    differ = {}
    for key, value in usual.items():
        if isinstance(value, dict):
            for k in value.keys() | forked[key].keys():
                if value.get(k) != forked[key].get(k):
                    differ[f"{key}[{k}]"] = (forked[key].get(k), value.get(k))
        elif forked[key] != value:
            differ[key] = (forked[key], value)
    assert not differ, differ


def test_no_zygote_when_the_kernels_blas_may_start_threads(monkeypatch):
    # chapters read one after another keep BLAS's own threads: kernels start the usual way
    monkeypatch.setattr(sys, "path", [str(ROOT / "_ext"), *sys.path])
    for name in parallel_read.ONE_THREAD:
        monkeypatch.delenv(name, raising=False)
    fork_kernels.start_zygote(None, _Config())
    assert not fork_kernels._ZYGOTE and fork_kernels.ADDRESS_ENV not in os.environ
