"""Each chapter's kernel forked from a process that has already imported the libraries.

Every chapter is executed in a fresh kernel (myst-nb -> nbclient -> jupyter_client), and a fresh
``python -m ipykernel_launcher`` spends about 1.5-2 s of CPU importing ipykernel, numpy,
pyarrow, scipy and matplotlib before the chapter's first cell runs, and IPython's full garbage
collection at its exit scans all of it again -- ten chapters, about a quarter of a second
build's CPU. This extension starts, once per build, a *zygote*: a
process that imports those libraries (:data:`PRELOAD`) and nothing else -- no ``squeal``, no
chapter code, no kernel -- and then only waits. Each kernel is a ``fork()`` of it, made to look
exactly like a kernel jupyter_client would have started with ``python -m ipykernel_launcher -f
<connection file>``: its own new process and process group, the environment, working directory,
``sys.argv`` and ``sys.path[0]`` that launch would have had, the reading process's stdout and
stderr, ``/dev/null`` as stdin, a fresh seed for numpy's global random state, and the normal
interpreter exit (non-daemon threads joined, ``atexit`` run). Nothing of one chapter can reach
another: the zygote never runs a cell, and each kernel is a separate process that ends with its
chapter. A failing cell fails the build exactly as before (the kernel is the same ipykernel).
What a chapter could tell apart: the preloaded modules are in ``sys.modules`` before it imports
them, and they sit in the garbage collector's permanent generation (``gc.freeze()``, Python's
recipe for fork without exec: a kernel's collections neither scan nor copy them). The glued
values and pages of the book are the same with and without it (checked on the whole book, and
by ``tests/book/test_book_build.py`` on a small one).

How it plugs in -- the documented extension point, a kernel provisioner:

- :class:`ForkedKernelProvisioner` is jupyter_client's ``LocalProvisioner`` (ports, connection
  file, signals to the kernel's process group, waiting) with only ``launch_kernel`` replaced: it
  asks the zygote for a fork instead of calling ``subprocess.Popen``, and holds a
  :class:`ForkedKernel`, which answers ``poll``/``wait``/``send_signal``/``kill`` like a
  ``Popen``. Any other kernel command (not ``<this python> -m ipykernel_launcher``) is launched
  by ``LocalProvisioner`` unchanged.
- It is registered under :data:`PROVISIONER` in the ``jupyter_client.kernel_provisioners``
  entry-point group (``pyproject.toml``), and chosen as the default provisioner of the build
  (``KernelProvisionerFactory.default_provisioner_name``, jupyter_client's configurable for
  kernel specs that name none; set here at ``config-inited``, before the reading processes are
  forked, and put back at the end).

Why hand-written: the standard library's fork server (``multiprocessing`` ``forkserver`` with
``set_forkserver_preload``) belongs to the one process that started it -- Sphinx reads each
chapter in a new process forked from the main one, where it cannot be used -- and it does not
hand a child the caller's stdout, stderr and environment; jupyter_client has no fork-based
provisioner. The server is small: one listening Unix socket created by the main process, one
connection per kernel (request with the three file descriptors; answers ``pid`` and, when the
kernel ends, its exit code).

The zygote runs no thread but its main one when it forks, except jemalloc's, which is fork-safe
(checked before it serves: :func:`_unsafe_threads`; it is started only when the kernels' BLAS
has one thread, ``parallel_read.ONE_THREAD``, as when chapters run in parallel: with
``book_read_jobs: 1`` kernels start the usual way), ends with the build
(``build-finished``) or when the main process is gone, and ends its kernels with it. Off with
``book_fork_kernels: false`` (the test that compares a build with and without it).
"""

from __future__ import annotations

import asyncio
import json
import os
import select
import signal
import socket
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

#: Name of the provisioner (entry point in pyproject.toml).
PROVISIONER = "squeal-forked-kernel"
#: Environment variable telling the reading processes where the zygote listens (a file
#: descriptor number of the listening socket is not inherited by forked readers' children, so a
#: path).
ADDRESS_ENV = "SQUEAL_KERNEL_ZYGOTE"
#: What the zygote imports: what every chapter's kernel imports anyway -- ipykernel and IPython,
#: and the libraries of the chapters and of ``squeal`` (numpy, pyarrow, scipy, matplotlib,
#: myst_nb's glue; jinja2 for pandas' styled tables). Nothing of ``squeal`` itself or of a
#: chapter. Not ipykernel's debugger (debugpy): it imports pydevd, whose start-up checks and
#: exit handlers are its own business. Not pandas: it fixes display
#: options at import from whether it runs in a kernel (``display.max_columns`` 20 in a kernel,
#: 0 outside one) and from stdout's encoding, so a kernel imports it itself (0.2 s).
#: ``tests/book/test_fork_kernels.py`` checks that a forked kernel's state -- these libraries'
#: settings, environment, paths, signals -- is that of a kernel started the usual way.
PRELOAD = ("ipykernel.kernelapp", "ipykernel.ipkernel", "numpy", "pyarrow", "pyarrow.parquet",
           "pyarrow.compute", "pyarrow.csv", "scipy.special", "scipy.stats", "scipy.optimize",
           "scipy.integrate", "matplotlib", "matplotlib.pyplot",
           "myst_nb.ext.glue", "jinja2")
#: The environment variables only the build needs; a kernel's environment is as without them.
BUILD_ONLY_ENV = (ADDRESS_ENV,)
_HEADER = struct.Struct("!I")


# ----------------------------------------------------------------------------------------------
# The zygote (runs as ``python fork_kernels.py --serve FD``).

#: Threads that may run in the zygote when it forks: pyarrow's jemalloc starts its background
#: purging thread at import; jemalloc is fork-safe by design (its pthread_atfork handlers hold
#: its locks across the fork, and a child starts with background threads off, purging inline).
FORK_SAFE_THREADS = {"jemalloc_bg_thd"}


def _unsafe_threads() -> list[str]:
    """Names of this process's native threads other than the main one and
    :data:`FORK_SAFE_THREADS` (Python's threads and any library's)."""
    names = []
    for task in sorted(os.listdir("/proc/self/task")):
        if int(task) == os.getpid():
            continue
        with open(f"/proc/self/task/{task}/comm") as f:
            name = f.read().strip()
        if name not in FORK_SAFE_THREADS:
            names.append(name)
    return names


def _recv_exact(conn: socket.socket, n: int) -> bytes:
    data = b""
    while len(data) < n:
        part = conn.recv(n - len(data))
        if not part:
            raise ConnectionError("request cut short")
        data += part
    return data


def _become_kernel(request: dict, fds: list[int]) -> int:
    """In the forked child: turn into ``python -m ipykernel_launcher ...``; its exit code."""
    import runpy

    os.setsid()  # its own process group, as jupyter_client's launch gives it
    for target, fd in zip((0, 1, 2), fds, strict=True):
        os.dup2(fd, target)
    for fd in fds:
        if fd > 2:
            os.close(fd)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    sys.argv = [request["argv"][0], *request["argv"][3:]]  # runpy puts the module's path first
    sys.path[0] = os.getcwd()  # what `python -m` puts there
    numpy_random = sys.modules.get("numpy.random")
    if numpy_random is not None:
        numpy_random.seed()  # a fresh process seeds numpy's global state from the OS
    try:
        runpy.run_module("ipykernel_launcher", run_name="__main__", alter_sys=True)
    except SystemExit as stop:
        code = stop.code
        return code if isinstance(code, int) else (0 if code is None else 1)
    return 0


def serve(listen_fd: int) -> int:
    """Import :data:`PRELOAD`, then fork one kernel per request on the listening socket."""
    import gc
    import importlib

    parent = os.getppid()
    # ipykernel reads these at import (class defaults): give them their value in a kernel.
    os.environ.setdefault("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    os.environ["JPY_PARENT_PID"] = str(os.getpid())  # a kernel polls for the zygote's end
    for name in PRELOAD:
        importlib.import_module(name)
    # The garbage collector's documented recipe for fork without exec: the imported objects
    # go to a permanent generation, so a kernel's collections (IPython runs a full one at
    # exit) neither scan them nor write to their pages (which would copy them, page by page).
    gc.collect()
    gc.freeze()
    unsafe = _unsafe_threads()
    if unsafe:
        sys.stderr.write(f"fork_kernels: the zygote runs threads {unsafe} after its imports; "
                         "forking it would not be safe\n")
        return 1
    listener = socket.socket(fileno=listen_fd)
    kernels: dict[int, socket.socket] = {}  # pid -> connection of the reading process
    wake_r, wake_w = os.pipe()
    os.set_blocking(wake_w, False)
    signal.set_wakeup_fd(wake_w)
    signal.signal(signal.SIGCHLD, lambda *_: None)
    signal.signal(signal.SIGTERM, lambda *_: None)
    stopping = False
    me = os.getpid()
    try:
        while not stopping:
            ready, _, _ = select.select([listener, wake_r], [], [], 1.0)
            if wake_r in ready:
                signals = os.read(wake_r, 64)
                stopping = signal.SIGTERM in signals
            while kernels:  # report every kernel that has ended
                pid, status, usage = os.wait4(-1, os.WNOHANG)
                if pid == 0:
                    break
                conn = kernels.pop(pid, None)
                if conn is not None:
                    cpu = usage.ru_utime + usage.ru_stime
                    try:
                        conn.sendall(f"exit {os.waitstatus_to_exitcode(status)} {cpu:.6f}\n"
                                     .encode())
                    except OSError:
                        pass
                    conn.close()
            if os.getppid() != parent:
                stopping = True
            if listener in ready and not stopping:
                conn, _ = listener.accept()
                try:
                    head, fds, _, _ = socket.recv_fds(conn, _HEADER.size, 3)
                    request = json.loads(_recv_exact(conn, _HEADER.unpack(head)[0]))
                except (OSError, ValueError, struct.error):
                    request = None
                if request is None or len(fds) != 3:
                    for fd in fds:
                        os.close(fd)
                    conn.close()
                    continue
                pid = os.fork()
                if pid == 0:  # the kernel
                    signal.set_wakeup_fd(-1)
                    for number in (signal.SIGCHLD, signal.SIGTERM):
                        signal.signal(number, signal.SIG_DFL)
                    for fd in (wake_r, wake_w):
                        os.close(fd)
                    listener.close()
                    conn.close()
                    for other in kernels.values():
                        other.close()
                    kernels.clear()
                    raise SystemExit(_become_kernel(request, fds))
                for fd in fds:
                    os.close(fd)
                kernels[pid] = conn
                conn.sendall(f"pid {pid}\n".encode())
    finally:
        if os.getpid() == me:
            for pid in kernels:  # the build is over or gone: so are its kernels
                try:
                    os.killpg(pid, signal.SIGKILL)
                except OSError:
                    pass
    return 0


# ----------------------------------------------------------------------------------------------
# The reading processes' side: the provisioner and a Popen-like kernel handle.

#: CPU time [s] of each forked kernel of this process that has ended (the zygote reaps them).
_REAPED_CPU_S: list[float] = []


def reaped_kernels_cpu_s() -> float:
    """CPU time [s] of the kernels this process had forked and that have ended: what
    ``getrusage(RUSAGE_CHILDREN)`` counts for kernels started as its own children
    (``parallel_read`` adds it to a chapter's kernel CPU)."""
    return sum(_REAPED_CPU_S)


class ForkedKernel:
    """A kernel forked by the zygote, with the part of ``subprocess.Popen`` that
    jupyter_client's ``LocalProvisioner`` uses (``pid``, ``poll``, ``wait``, ``send_signal``,
    ``kill``, ``terminate``, ``returncode``; no pipes)."""

    stdin = stdout = stderr = None

    def __init__(self, address: str, argv: list[str], env: dict, cwd: str) -> None:
        self.returncode: int | None = None
        self._conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        body = json.dumps({"argv": argv, "env": env, "cwd": cwd}).encode()
        try:
            self._conn.connect(address)
            with open(os.devnull, "rb") as devnull:
                socket.send_fds(self._conn, [_HEADER.pack(len(body))],
                                [devnull.fileno(), 1, 2])  # what a Popen child inherits
            self._conn.sendall(body)
            self._reader = self._conn.makefile("rb")
            line = self._reader.readline().decode()
        except OSError as error:
            line = f"({error})"
        if not line.startswith("pid "):
            self._conn.close()
            raise RuntimeError(f"the kernel zygote of _ext/fork_kernels.py started no kernel "
                               f"{line.strip()}; its own error, if any, is printed above")
        self.pid = int(line.split()[1])

    def _read_exit(self, timeout: float | None) -> None:
        ready, _, _ = select.select([self._conn], [], [], timeout)
        if ready:
            words = self._reader.readline().decode().split()
            if words[:1] == ["exit"]:
                self.returncode = int(words[1])
                _REAPED_CPU_S.append(float(words[2]))
            else:  # the zygote is gone, and with it the kernel
                self.returncode = -signal.SIGKILL
            self._reader.close()
            self._conn.close()

    def poll(self) -> int | None:
        if self.returncode is None:
            self._read_exit(0)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        if self.returncode is None:
            self._read_exit(timeout)
        if self.returncode is None:
            raise subprocess.TimeoutExpired("forked kernel", timeout)
        return self.returncode

    def send_signal(self, signum: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, signum)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


def _is_plain_ipykernel(cmd: list[str]) -> bool:
    return (len(cmd) >= 3 and cmd[1:3] == ["-m", "ipykernel_launcher"]
            and Path(cmd[0]).resolve() == Path(sys.executable).resolve())


def _provisioner_class():
    from jupyter_client.provisioning import LocalProvisioner

    class ForkedKernelProvisioner(LocalProvisioner):
        """jupyter_client's ``LocalProvisioner``, launching ipykernel by a fork of the zygote
        (see the module docstring)."""

        async def launch_kernel(self, cmd, **kwargs):
            address = os.environ.get(ADDRESS_ENV)
            plain = all(kwargs.get(k) is None for k in ("stdin", "stdout", "stderr"))
            if not (address and plain and _is_plain_ipykernel(cmd)):
                return await super().launch_kernel(cmd, **kwargs)
            env = {k: v for k, v in (kwargs.get("env") or os.environ).items()
                   if k not in BUILD_ONLY_ENV}
            env["JPY_PARENT_PID"] = str(os.getpid())  # as jupyter_client's launch sets it
            cwd = str(kwargs.get("cwd") or os.getcwd())
            loop = asyncio.get_running_loop()
            self.process = await loop.run_in_executor(None, ForkedKernel, address, cmd, env, cwd)
            self.pid = self.pgid = self.process.pid  # the kernel leads its own process group
            self.cwd = cwd
            return self.connection_info

    return ForkedKernelProvisioner


def __getattr__(name):  # the entry point names ForkedKernelProvisioner; imported only then
    if name == "ForkedKernelProvisioner":
        cls = _provisioner_class()
        globals()[name] = cls
        return cls
    raise AttributeError(name)


# ----------------------------------------------------------------------------------------------
# The Sphinx extension (main process).

_ZYGOTE: dict = {}


def _registered() -> bool:
    from importlib.metadata import entry_points

    return bool(entry_points(group="jupyter_client.kernel_provisioners", name=PROVISIONER))


def _factory():
    from jupyter_client.provisioning.factory import KernelProvisionerFactory

    return KernelProvisionerFactory.instance()


def start_zygote(app, config) -> None:
    from parallel_read import ONE_THREAD

    if not config.book_fork_kernels or _ZYGOTE:
        return
    reason = None
    if not _registered():
        reason = f"provisioner {PROVISIONER!r} not installed (run `make setup`)"
    elif any(os.environ.get(name) != value for name, value in ONE_THREAD.items()):
        # chapters read one after another (book_read_jobs: 1) keep BLAS's own threads, and a
        # process running threads cannot be forked safely
        reason = "the kernels' BLAS may start threads"
    if reason:
        from sphinx.util import logging

        logging.getLogger(__name__).info(f"fork_kernels: {reason}; kernels start the usual way")
        return
    folder = tempfile.mkdtemp(prefix="squeal-kernels-")
    address = os.path.join(folder, "zygote.sock")
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    listener.bind(address)
    listener.listen(64)
    process = subprocess.Popen(
        [sys.executable, str(Path(__file__).resolve()), "--serve", str(listener.fileno())],
        pass_fds=[listener.fileno()], stdin=subprocess.DEVNULL)
    listener.close()  # the zygote holds it; connections wait in its backlog until it is ready
    factory = _factory()
    _ZYGOTE.update(process=process, folder=folder, owner=os.getpid(),
                   default=factory.default_provisioner_name)
    os.environ[ADDRESS_ENV] = address
    factory.default_provisioner_name = PROVISIONER


def stop_zygote(app=None, exception=None) -> None:
    if _ZYGOTE.get("owner") != os.getpid():  # only the main process that started it
        return
    process = _ZYGOTE.pop("process")
    for name in BUILD_ONLY_ENV:
        os.environ.pop(name, None)
    _factory().default_provisioner_name = _ZYGOTE.pop("default")
    process.terminate()
    try:
        process.wait(timeout=10)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    folder = _ZYGOTE.pop("folder")
    _ZYGOTE.clear()
    for path in Path(folder).iterdir():
        path.unlink()
    os.rmdir(folder)


def setup(app):
    import atexit

    app.add_config_value("book_fork_kernels", True, "env", types=[bool])
    # after parallel_read's config-inited (priority 500), which sets the BLAS thread counts
    app.connect("config-inited", start_zygote, priority=600)
    app.connect("build-finished", stop_zygote)
    atexit.register(stop_zygote)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    if sys.argv[1:2] == ["--serve"]:
        code = serve(int(sys.argv[2]))
        # the zygote holds nothing to save: skip tearing down its imported libraries (a few
        # tenths of a second the build would wait for at its end)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit("usage: fork_kernels.py --serve FD (started by the Sphinx extension)")
