"""The engine of sweeps and campaigns: chunks of work on a ``dask.distributed`` cluster.

- :func:`connect` gives a client: a :class:`distributed.LocalCluster` of processes with one
  thread each (Pinocchio and numpy hold the GIL), its scheduler, workers and dashboard on
  127.0.0.1 only; or an existing scheduler (``tcp://HOST:8786``), refused in one line within
  a short timeout when it cannot be reached, before any work. The local cluster's scratch
  files (Dask's ``local_directory``: lock files, spilled data) go in a folder of their own,
  under the run's output folder when there is one (``DIR/.dask-scratch-*``), and the folder is
  removed when the cluster closes: nothing is left in the system temp folder.
- :func:`execute` submits one task per chunk ``func(shared, start, stop) -> DataFrame``
  (``shared`` scattered once to the workers: plain parameters, never a Pinocchio model; each
  worker builds its robots from :class:`~psp3_pin.model.params.Psp3Params`). As the chunks
  complete (``as_completed``), the client writes each one to ``DIR/parts/part-NNNNNN.parquet``
  atomically (temporary file and rename), so a run that is killed keeps its finished chunks,
  and a resumed run computes only the missing ones.
- :class:`OutputDir` owns the output folder: ``config.json`` (the canonical configuration, so
  that a resumed run refuses a changed one), the parts, ``results.parquet`` and, on request,
  ``results.csv``. An existing folder is refused without ``resume`` or ``force``; ``force``
  removes only the files a run writes.
"""

from __future__ import annotations

import contextlib
import logging
import re
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path

from .._io import atomic_path, short
from ..errors import UsageError

__all__ = ["LOOPBACK", "OutputDir", "SchedulerUnreachable", "chunks", "connect", "execute",
           "run_job"]

#: The only address a local cluster listens on.
LOOPBACK = "127.0.0.1"
#: Seconds to wait for an existing scheduler before giving up.
CONNECT_TIMEOUT = 5.0

#: The name of a local cluster's scratch folder in the output folder begins with this.
SCRATCH_PREFIX = ".dask-scratch-"

_ADDRESS = re.compile(r"^(tcp|tls)://[A-Za-z0-9.\-\[\]:]+:\d{1,5}$")
_PART = "part-{:06d}.parquet"


class SchedulerUnreachable(UsageError):
    """The scheduler given cannot be reached (exit status 2, before any work)."""


def _need_dask():
    try:
        import distributed
    except ImportError:  # pragma: no cover - the sweep extra is not installed
        raise UsageError('sweeps and campaigns need dask.distributed, pandas and pyarrow: '
                         'pip install "psp3-noc[sweep]"') from None
    return distributed


@contextlib.contextmanager
def _scratch_folder(under: str | Path | None) -> Iterator[str]:
    """A new folder for a local cluster's scratch files, removed on exit.

    ``under``: where (``None``: the system temp folder); made if absent, and then removed too
    if it is left empty.
    """
    made = None
    if under is not None:
        under = Path(under)
        if not under.exists():
            under.mkdir()  # the output folder, checked before (OutputDir), made a little early
            made = under
    path = tempfile.mkdtemp(prefix=SCRATCH_PREFIX if under is not None else "psp3-dask-",
                            dir=under)
    try:
        yield path
    finally:
        shutil.rmtree(path, ignore_errors=True)
        if made is not None:
            with contextlib.suppress(OSError):
                made.rmdir()  # only if empty: a run that wrote nothing leaves no folder


@contextlib.contextmanager
def connect(scheduler: str | None = None, workers: int = 2, *,
            timeout: float = CONNECT_TIMEOUT, echo: Callable[[str], None] | None = print,
            scratch: str | Path | None = None) -> Iterator[object]:
    """A ``distributed.Client``, closed (with its local cluster) on exit.

    Args:
        scheduler: ``tcp://HOST:PORT`` of an existing scheduler, or ``None`` for a local
            cluster of ``workers`` processes with one thread each, on 127.0.0.1 only.
        workers: processes of the local cluster.
        timeout: seconds to wait for an existing scheduler.
        echo: receives the line with the dashboard's address (``None``: silent).
        scratch: the folder under which the local cluster keeps its scratch files, in a
            folder of their own removed on exit (the run's output folder; ``None``: the system
            temp folder). An existing scheduler's workers keep their own.

    Raises:
        UsageError: a malformed address.
        SchedulerUnreachable: the scheduler does not answer within ``timeout``.
    """
    distributed = _need_dask()
    cluster = None
    with contextlib.ExitStack() as stack:  # its last exit: the scratch folder removed
        if scheduler is not None:
            if not _ADDRESS.match(scheduler):
                raise UsageError(f"--scheduler {short(scheduler, 60)!r}: expected an address "
                                 "such as tcp://HOST:8786")
            try:
                client = distributed.Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError) as exc:
                raise SchedulerUnreachable(
                    f"cannot reach the scheduler at {scheduler} within {timeout:g} s "
                    f"({type(exc).__name__}); start it (dask scheduler) or check the address"
                ) from None
        else:
            import dask

            folder = stack.enter_context(_scratch_folder(scratch))
            # the scheduler's and the workers' lock files too (dask's temporary-directory)
            stack.enter_context(dask.config.set({"temporary-directory": folder}))
            cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, host=LOOPBACK,
                dashboard_address=f"{LOOPBACK}:0", silence_logs=logging.ERROR,
                local_directory=folder)
            client = distributed.Client(cluster)
        try:
            if echo is not None:
                echo(f"dask dashboard: {client.dashboard_link}")
            yield client
        finally:
            client.close()
            if cluster is not None:
                cluster.close()


def chunks(count: int, size: int) -> list[tuple[int, int]]:
    """``[start, stop)`` ranges of at most ``size`` covering ``range(count)``."""
    return [(s, min(s + size, count)) for s in range(0, count, size)]


class OutputDir:
    """The output folder of a run (see the module docstring).

    Args:
        path: the folder.
        canonical: the configuration as canonical text (:meth:`SweepConfig.canonical`).
        resume: continue a run of the same configuration.
        force: start again, removing the files of an earlier run (only those).
        extra: further file names that a run writes there (figures), removed by ``force``.

    Raises:
        UsageError: the folder exists without ``resume`` or ``force``, is not a folder, its
            parent does not exist, or (``resume``) it holds a run of another configuration.
    """

    OWN = ("config.json", "results.parquet", "results.csv")

    def __init__(self, path: str | Path, canonical: str, *, resume: bool = False,
                 force: bool = False, extra: tuple[str, ...] = ()):
        self.path, self.canonical = Path(path), canonical
        self.parts = self.path / "parts"
        self.own = self.OWN + tuple(extra)
        if self.path.exists() and not self.path.is_dir():
            raise UsageError(f"--output {short(self.path)} is not a folder; give a folder")
        if not self.path.parent.is_dir():
            raise UsageError(f"the folder {short(self.path.parent)} does not exist; create it "
                             "first")
        self.resume = resume and (self.path / "config.json").is_file()
        if self.path.is_dir() and any(not p.name.startswith(SCRATCH_PREFIX)
                                      for p in self.path.iterdir()):
            if resume and not self.resume:
                raise UsageError(f"{short(self.path)} holds no run to resume (no config.json);"
                                 " choose another --output")
            if self.resume:
                old = (self.path / "config.json").read_text(encoding="utf-8")
                if old.strip() != canonical.strip():
                    raise UsageError(f"{short(self.path)} holds a run of another "
                                     "configuration; --resume needs the same one (use --force "
                                     "to start again, or another --output)")
            elif not force:
                raise UsageError(f"{short(self.path)} exists; use --resume to finish its run, "
                                 "--force to start again, or another --output")

    def prepare(self) -> None:
        """Create the folder and write ``config.json``.

        Without ``resume``, the files of an earlier run (and only those) are removed first.
        """
        self.path.mkdir(exist_ok=True)
        if self.parts.is_dir():  # the temporary files of a killed run's last writes
            for tmp in self.parts.glob(".part-*"):
                tmp.unlink()
        if not self.resume:
            for name in self.own:
                with contextlib.suppress(FileNotFoundError):
                    (self.path / name).unlink()
            if self.parts.is_dir():
                for part in self.parts.glob("part-*.parquet"):
                    part.unlink()
        self.parts.mkdir(exist_ok=True)
        with atomic_path(self.path / "config.json") as tmp:
            tmp.write_text(self.canonical + "\n", encoding="utf-8")

    def done(self) -> set[int]:
        """The indices of the chunks already on disk."""
        out = set()
        for part in self.parts.glob("part-*.parquet"):
            with contextlib.suppress(ValueError):
                out.add(int(part.stem.split("-")[1]))
        return out

    def write_part(self, index: int, frame) -> None:
        """Write one chunk's table atomically."""
        with atomic_path(self.parts / _PART.format(index)) as tmp:
            frame.to_parquet(tmp, index=False)

    def read_parts(self, count: int):
        """All the chunks, in order, as one table."""
        import pandas as pd

        return pd.concat([pd.read_parquet(self.parts / _PART.format(i)) for i in range(count)],
                         ignore_index=True)

    def write_results(self, frame, csv: bool) -> list[Path]:
        """``results.parquet`` (and ``results.csv``), atomically; returns the paths."""
        written = [self.path / "results.parquet"]
        with atomic_path(written[0]) as tmp:
            frame.to_parquet(tmp, index=False)
        if csv:
            written.append(self.path / "results.csv")
            with atomic_path(written[1]) as tmp:
                frame.to_csv(tmp, index=False, float_format="%.17g")
        return written


def execute(client, func: Callable, shared: object, ranges: list[tuple[int, int]],
            out: OutputDir | None = None, progress: Callable[[int], None] | None = None):
    """Run ``func(shared, start, stop)`` for every range on the cluster; one table.

    Args:
        client: a ``distributed.Client``.
        func: a module-level function returning a ``pandas.DataFrame`` for its range.
        shared: what every chunk needs (scattered once; plain picklable data).
        ranges: the chunks.
        out: the output folder (``None``: nothing is written, the chunks stay in memory).
        progress: called with 1 after each chunk (the chunks already done count at once).

    Returns:
        the table of all chunks in order; ``.attrs["computed_chunks"]`` lists the chunks
        computed by this call (the others were on disk).
    """
    import pandas as pd

    distributed = _need_dask()
    done = out.done() if out is not None else set()
    todo = [i for i in range(len(ranges)) if i not in done]
    if progress is not None and done:
        progress(len(ranges) - len(todo))
    frames: dict[int, object] = {}
    if todo:
        # a key of its own (hash=False): an earlier run's copy may still be being released
        data = client.scatter(shared, broadcast=True, hash=False)
        futures = {client.submit(func, data, *ranges[i], pure=False): i for i in todo}
        try:
            for future in distributed.as_completed(futures):
                frame = future.result()  # raises a chunk's error (a bug: the rows catch ours)
                index = futures[future]
                if out is not None:
                    out.write_part(index, frame)
                else:
                    frames[index] = frame
                if progress is not None:
                    progress(1)
        finally:
            client.cancel(list(futures))
    if out is not None:
        table = out.read_parts(len(ranges))
    else:
        table = pd.concat([frames[i] for i in range(len(ranges))], ignore_index=True)
    table.attrs["computed_chunks"] = todo
    return table


def run_job(func: Callable, shared: object, ranges: list[tuple[int, int]], canonical: str, *,
            csv: bool = False, workers: int = 2, client=None, output: str | Path | None = None,
            resume: bool = False, force: bool = False, scheduler: str | None = None,
            progress: Callable[[int], None] | None = None,
            echo: Callable[[str], None] | None = None, extra: tuple[str, ...] = ()):
    """A whole run: check the folder, connect, prepare the folder, execute, write the results.

    The folder is checked before the connection and prepared only after it, so that a bad
    folder or an unreachable scheduler is an error before anything is written. Arguments as
    :func:`psp3_pin.sweep.run`; ``canonical`` and ``extra`` as :class:`OutputDir`.
    """
    out = None if output is None else OutputDir(output, canonical, resume=resume, force=force,
                                                extra=extra)

    def go(client):
        if out is not None:
            out.prepare()
        table = execute(client, func, shared, ranges, out, progress)
        if out is not None:
            table.attrs["written"] = out.write_results(table, csv)
        return table

    if client is not None:
        return go(client)
    with connect(scheduler, workers, echo=echo, scratch=output) as own:
        return go(own)
