"""Running a study: chunked, parallel, resumable; results as a labelled ``xarray.Dataset``.

This is where plain arrays become labelled data (the only place in kiriskin that
imports xarray for maps). A study's grid is cut into hyper-rectangular **blocks** of
at most ``block_points`` points (:meth:`~kiriskin.maps.spec.Study.blocks`); memory
is bounded by the block size times the number of concurrent workers, whatever the
number of points.

Execution, chosen by keyword:

* ``workers=1``: serial; ``workers=k`` (default: the number of CPUs): a thread pool
  (numpy releases the GIL in the kernels);
* ``scheduler="tcp://host:port"`` (or a ``dask.distributed.Client``): every block is
  one Dask task. With a ``store``, workers write their blocks into it directly, so the
  store path must be visible to every worker (shared file system).

Storage: without ``store`` the result is an in-memory Dataset. With ``store`` (a
``.zarr`` directory) every block is written into chunks aligned with it and then
marked done in the store's ``_done`` array (one chunk file per block). Chunk files
are written through a temporary file and renamed (zarr's ``LocalStore``), so a
sweep killed at any instant leaves finished blocks intact; running the same study
into the same store again computes only the blocks not marked done. A store made
by a different study is refused, never overwritten.

Concurrency: a run into a store (or into a ``.nc`` through its partial store) holds
an exclusive lock on the target (:func:`target_lock`, a hidden ``.NAME.lock`` file
beside it, `filelock <https://py-filelock.readthedocs.io>`_, and the lock every atomic writer
of that target takes, :func:`kiriskin.fileio.target_lock`); a second run on the
same target is refused at once with a message naming the target, or, with
``wait=True`` (``kiriskin map --wait``), queues behind the first. While holding the
lock a run removes the temporaries of killed runs of the same target. Each finished
block also records a digest of its values (``_digest``, a CRC-32 of the block's bytes, the
check of zip and PNG: any change of up to 32 consecutive bits is found, any other with
probability 1 − 2⁻³²); a resumed run recomputes every block whose stored values no longer
match its digest instead of trusting its done mark. Stores written before the CRC carry
BLAKE2b digests, and are checked with that (the ``algorithm`` attribute of ``_digest``).

The Dataset: one dimension per axis (named after the first member of a tie), or a
``sample`` dimension for sampled studies; coordinates in the paper's normalised units;
variables of the study's evaluator plus its derived expressions; ``attrs`` carry
units, descriptions, ties, the fixed parameters and the complete study as JSON
(``attrs["study"]``, read back with :func:`study_of`).
"""

from __future__ import annotations

import contextlib
import functools
import math
import logging
import os
import shutil
import sys
import tempfile
import warnings
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

from kiriskin import netcdf
from kiriskin.errors import KiriskinError
from kiriskin.fileio import temp_prefix
from kiriskin.maps import evaluate as ev
from kiriskin.maps.spec import PARAM_INFO, SAMPLE_DIM, Study

log = logging.getLogger(__name__)

#: Default block size (points) of the kinematic evaluator; each evaluator brings its own.
DEFAULT_BLOCK_POINTS = ev.DEFAULT_BLOCK_POINTS
DONE = "_done"
DIGEST = "_digest"
#: The digest of new stores (``"crc32"``, about 6 times faster than ``"blake2b"``, which stores
#: without an ``algorithm`` attribute on their ``_digest`` array were written with).
DIGEST_ALGORITHM = "crc32"


class StoreError(KiriskinError):
    """A result store cannot be used for this study (made by another study, incomplete)."""


# ------------------------------------------------------------------ metadata
def _evaluator(study: Study):
    return ev.get(study.evaluator)


def dataset_attrs(study: Study) -> dict:
    from kiriskin import __version__

    fixed = study.fixed
    options = _evaluator(study).resolve_options(study.evaluator_options)
    return {
        "Conventions": netcdf.CONVENTIONS,
        "title": f"kiriskin design map: {study.name}",
        "study_name": study.name,
        "description": study.description,
        "family": study.base.family,
        "evaluator": study.evaluator,
        "read_at": _evaluator(study).read_at,
        "ties": "; ".join(study.ties),
        "fixed": ", ".join(f"{k} = {v!r}" for k, v in fixed.items()),
        "normalisation": "lengths by the panel size (w/L, l/L, h/L), areas by Lx*Ly, angles in rad",
        "Lx": study.base.Lx,
        "Ly": study.base.Ly,
        "unit": study.base.unit,
        "study": study.to_json(),
        "kiriskin_version": __version__,
        **({"evaluator_options": ", ".join(f"{k} = {v}" for k, v in options.items())} if options else {}),
    }


def _var_attrs(study: Study, name: str, var: ev.Variable) -> dict:
    attrs = {"units": var.units, "long_name": var.long_name}
    if var.symbol:
        attrs["symbol"] = var.symbol
    attrs.update({k: v for k, v in var.extra.items()})
    if name == "first_violation" and study.evaluator == "kinematics":
        from kiriskin.admissibility import conditions

        ids = [c.id for c in conditions(study.base.family)]
        attrs["flag_values"] = np.arange(-1, len(ids), dtype=np.int8)
        attrs["flag_meanings"] = " ".join(["none"] + ids)
        attrs["conditions"] = "; ".join(f"{c.id}: {c.formula()}" for c in conditions(study.base.family))
    return attrs


def _coord_vars(study: Study) -> dict:
    coords = study.coords()
    out = {}
    for ax in study.axes:
        info = PARAM_INFO[ax.name]
        attrs = {"units": info["units"], "long_name": info["long_name"], "symbol": info["symbol"]}
        if ax.tied:
            attrs["tie"] = ax.label
            attrs["tied_params"] = " ".join(ax.params)
            attrs["long_name"] += " (tied: " + ax.label + ")"
        dim = SAMPLE_DIM if study.sampled else ax.name
        out[ax.name] = (dim, coords[ax.name], attrs)
    if study.sampled:
        out[SAMPLE_DIM] = (SAMPLE_DIM, np.arange(study.size), {"long_name": f"{study.sampling.method} sample index"})
    return out


def to_dataset(study: Study, arrays: dict[str, np.ndarray]):
    """Attach labels, coordinates and attrs to plain result arrays (shaped like the study)."""
    import xarray as xr

    variables = ev.variables(study)
    data = {k: (study.dims, arrays[k], _var_attrs(study, k, variables[k])) for k in variables}
    return xr.Dataset(data, coords=_coord_vars(study), attrs=dataset_attrs(study))


def study_of(ds) -> Study:
    """The study stored in a map's attrs."""
    if "study" not in ds.attrs:
        raise StoreError("the dataset has no 'study' attribute (not a kiriskin map)")
    return Study.from_json(ds.attrs["study"])


# ------------------------------------------------------------------ per-process caches (workers too)
@functools.lru_cache(maxsize=8)
def _study_cache(study_json: str, block_points: int):
    study = Study.from_json(study_json)
    return study, study.coords(), study.blocks(block_points)


@functools.lru_cache(maxsize=8)
def _zarr_arrays(path: str, names: tuple[str, ...]):
    import zarr

    g = zarr.open_group(path, mode="r+", use_consolidated=False)
    extra = (DONE, DIGEST) if DIGEST in g else (DONE,)
    return {n: zarr.open_array(store=path, path=n, mode="r+") for n in names + extra}


def block_digest(values: dict[str, np.ndarray], dtypes: dict[str, np.dtype] | None = None,
                 algorithm: str = DIGEST_ALGORITHM) -> int:
    """Digest of one block's values (variables in name order, NaNs made canonical):
    ``"crc32"`` (32 bits) or ``"blake2b"`` (64 bits, stores written before the CRC).

    >>> a = {"x": np.array([1.0, np.nan])}
    >>> block_digest(a) == block_digest({"x": np.array([1.0, -np.nan])})
    True
    >>> block_digest(a) == block_digest({"x": np.array([1.0, 2.0])})
    False
    """
    if algorithm == "crc32":
        import zlib

        crc = 0

        def update(b):
            nonlocal crc
            crc = zlib.crc32(b, crc)
    elif algorithm == "blake2b":
        import hashlib

        h = hashlib.blake2b(digest_size=8)
        update = h.update
    else:
        raise KiriskinError(f"algorithm must satisfy 'crc32 or blake2b', got {algorithm!r}")
    for name in sorted(values):
        v = np.ascontiguousarray(values[name], dtype=None if dtypes is None else dtypes[name])
        if v.dtype.kind in "fc":
            nan = np.isnan(v)
            if nan.any():  # one NaN bit pattern (a copy only then)
                v = np.where(nan, np.nan, v)
        update(name.encode())
        update(v.reshape(-1).view(np.uint8))  # the buffer, not a copy of it
    return crc if algorithm == "crc32" else int.from_bytes(h.digest(), "little")


def _digest_algorithm(digests) -> str:
    return digests.attrs.get("algorithm", "blake2b")


def _block_task(study_json: str, block_points: int, index: int, store: str | None):
    """Evaluate block ``index``; write it (and its done mark) into ``store`` or return it."""
    study, coords, blocks = _study_cache(study_json, block_points)
    block = blocks[index]
    res = ev.evaluate_block(study, block, coords)
    if store is None:
        return index, res
    arrs = _zarr_arrays(store, tuple(sorted(res)))
    for name, value in res.items():
        arrs[name][block] = value
    if DIGEST in arrs:  # stores made before digests existed have none
        arrs[DIGEST][index] = block_digest(res, {k: arrs[k].dtype for k in res}, _digest_algorithm(arrs[DIGEST]))
    arrs[DONE][index] = 1
    return index, None


# ------------------------------------------------------------------ stores
def _compressors():
    from zarr.codecs import BloscCodec

    return (BloscCodec(cname="lz4", clevel=1, shuffle="shuffle"),)


def _create_store(study: Study, path: Path, block_points: int) -> None:
    import dask.array as da
    import xarray as xr
    import zarr

    variables = ev.variables(study)
    bshape = study.block_shape(block_points)
    data = {k: (study.dims, da.zeros(study.shape, chunks=bshape, dtype=v.dtype), _var_attrs(study, k, v))
            for k, v in variables.items()}
    attrs = dataset_attrs(study)
    attrs["block_points"] = int(block_points)
    ds = xr.Dataset(data, coords=_coord_vars(study), attrs=attrs)
    enc = {k: {"chunks": bshape, "compressors": _compressors()} for k in variables}
    for k in variables:
        if np.dtype(variables[k].dtype).kind == "f":
            enc[k]["_FillValue"] = np.nan
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(path), suffix=".init", dir=path.parent))
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            ds.to_zarr(tmp, mode="w", compute=False, encoding=enc, zarr_format=3, consolidated=True)
        g = zarr.open_group(tmp, mode="r+", use_consolidated=False)
        n_blocks = len(study.blocks(block_points))
        g.create_array(DONE, shape=(n_blocks,), chunks=(1,), dtype="uint8", fill_value=0, dimension_names=("_block",),
                       attributes={"long_name": "block finished (1) or not (0)", "units": "1"})
        g.create_array(DIGEST, shape=(n_blocks,), chunks=(1,), dtype="uint64", fill_value=0, dimension_names=("_block",),
                       attributes={"long_name": "digest of each finished block's data", "units": "1",
                                   "algorithm": DIGEST_ALGORITHM})
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            zarr.consolidate_metadata(tmp)  # the consolidated metadata lists _done and _digest too
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _open_existing(study: Study, path: Path) -> int:
    import zarr

    try:
        g = zarr.open_group(path, mode="r")
        stored = g.attrs.get("study")
        block_points = int(g.attrs["block_points"])
    except Exception as exc:  # noqa: BLE001 - any failure means "not our store"
        raise StoreError(f"{path} exists but is not a kiriskin map store ({exc}); remove it or choose another path") from None
    if stored != study.to_json():
        raise StoreError(f"{path} holds a different study ({Study.from_json(stored).name!r}); "
                         f"remove it or choose another path")
    for leftover in path.rglob("*.partial"):  # temporaries of writes killed mid-way
        leftover.unlink(missing_ok=True)
    return block_points


def verify_blocks(study: Study, path: Path, block_points: int, done: np.ndarray) -> np.ndarray:
    """Blocks marked done whose stored values no longer match their digest (to recompute).

    Stores without digests (made by an older kiriskin) are trusted as they are.
    """
    import zarr

    g = zarr.open_group(str(path), mode="r", use_consolidated=False)
    if DIGEST not in g:
        return np.zeros_like(done)
    algorithm = _digest_algorithm(g[DIGEST])
    digests = g[DIGEST][:]
    names = sorted(ev.variables(study))
    arrs = {n: g[n] for n in names}
    blocks = study.blocks(block_points)
    bad = np.zeros_like(done)
    for i in np.flatnonzero(done):
        vals = {n: arrs[n][blocks[i]] for n in names}
        bad[i] = block_digest(vals, algorithm=algorithm) != int(digests[i])
    return bad


# ------------------------------------------------------------------ locks and leftovers
def lock_path(target: str | Path) -> Path:
    """The lock file of an output: a hidden ``.NAME.lock`` beside it."""
    t = Path(target)
    return t.with_name(f".{t.name}.lock")


def target_lock(target: str | Path, *, wait: bool = False):
    """Exclusive lock on ``target`` (a context manager); raise :class:`StoreError` if another
    run holds it, or wait for it when ``wait``."""
    from filelock import FileLock, Timeout

    from kiriskin.errors import OutputBusyError
    from kiriskin.fileio import target_lock as file_lock

    t = Path(target)
    t.parent.mkdir(parents=True, exist_ok=True)
    lock = FileLock(str(lock_path(t)), timeout=-1 if wait else 0)
    busy = (f"{t} is being written by another kiriskin run (it holds {lock_path(t).name}); "
            "wait for it to finish, or add --wait to queue behind it")
    try:
        lock.acquire()
    except Timeout:
        raise StoreError(busy) from None
    stack = contextlib.ExitStack()
    stack.callback(lock.release)
    try:  # and the lock every atomic writer of this target takes (kiriskin.fileio), for the whole run
        stack.enter_context(file_lock(t, wait=wait))
    except OutputBusyError:
        stack.close()
        raise StoreError(busy) from None
    return _Held(stack)


class _Held:
    def __init__(self, stack):
        self._stack = stack

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._stack.close()
        return False


def remove_leftovers(target: Path) -> list[Path]:
    """Remove temporaries that killed runs left beside ``target`` (call only under its lock)."""
    from kiriskin.fileio import remove_stale_temps

    gone = remove_stale_temps(target, locked=True)
    if gone:
        log.info("%s: removed %d temporary file(s) of an interrupted run", target, len(gone))
    return gone


def done_blocks(path: str | Path) -> np.ndarray:
    """Boolean array: which blocks of a store are finished."""
    import zarr

    return zarr.open_array(store=str(path), path=DONE, mode="r")[:].astype(bool)


def open_map(path: str | Path, *, allow_partial: bool = False):
    """Open a map written by :func:`run` or :func:`save` (``.zarr`` lazily, ``.nc`` loaded)."""
    import xarray as xr

    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(2, "No such file or directory", str(p))
    if p.is_dir():
        if not allow_partial:
            done = done_blocks(p)
            if not done.all():
                raise StoreError(f"{p}: only {int(done.sum())} of {done.size} blocks are finished; "
                                 f"run the study again into this store to resume")
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            ds = xr.open_zarr(p, consolidated=True)
        return ds.drop_vars([v for v in ds.variables if str(v).startswith("_")])
    with xr.open_dataset(p) as ds:
        return ds.load()


def save(ds, path: str | Path) -> Path:
    """Write a map to NetCDF (``.nc``) or Zarr (``.zarr``), atomically."""
    from kiriskin.fileio import atomic_path

    p = Path(path)
    if p.suffix == ".zarr":
        p.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(p), dir=p.parent))
        shutil.rmtree(tmp)
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Consolidated metadata", category=UserWarning)
            ds.to_zarr(tmp, mode="w", zarr_format=3, consolidated=True)
        if p.exists():
            shutil.rmtree(p)
        os.replace(tmp, p)
        return p
    ds, enc = netcdf.netcdf_ready(ds)
    with atomic_path(p) as tmp:
        ds.to_netcdf(tmp, encoding=enc)
    return p



# ------------------------------------------------------------------ execution
def _progress_bar(total: int, progress: bool | None, desc: str):
    if progress is None:
        progress = sys.stderr.isatty() and total >= 1_000_000
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="pt", unit_scale=True, desc=desc, disable=not progress, leave=False)


def _executor_map(fn: Callable, indices: Iterable[int], *, workers: int, client) -> Iterable:
    indices = list(indices)
    if client is not None:
        from dask.distributed import as_completed

        futures = [fn(client=client, index=i) for i in indices]
        for fut in as_completed(futures):
            yield fut.result()
            fut.release()
        return
    if workers <= 1 or len(indices) <= 1:
        for i in indices:
            yield fn(index=i)
        return
    with ThreadPoolExecutor(max_workers=workers) as pool:
        # bounded number of blocks in flight: memory stays ~ 2 blocks per worker
        pending = []
        it = iter(indices)
        for i in it:
            pending.append(pool.submit(fn, index=i))
            if len(pending) >= 2 * workers:
                yield pending.pop(0).result()
        for f in pending:
            yield f.result()


def _client_for(scheduler):
    if scheduler is None:
        return None, False
    if isinstance(scheduler, str):
        from dask.distributed import Client

        return Client(scheduler), True
    return scheduler, False  # a Client


#: The Dask setting kiriskin's own clusters drop: the nanny sets ``MALLOC_TRIM_THRESHOLD_`` in
#: its workers' environment (to give memory back to the system sooner), and an explicit trim
#: threshold also fixes glibc's mmap threshold at 128 KiB, so every temporary of a cache-sized
#: block is mapped and unmapped afresh: the kinematic kernels run about 3.5 times slower in such
#: a worker (measured: ``docs/notes/2026-12-25-map-speed.md``).
MALLOC_TRIM_KEY = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"


def local_cluster(workers: int, **kw):
    """A Dask ``LocalCluster`` of ``workers`` single-thread processes whose workers keep glibc's
    default allocator settings (no ``MALLOC_TRIM_THRESHOLD_``, :data:`MALLOC_TRIM_KEY`); ``kw``
    go to ``LocalCluster``.

    The variable is also kept out of the workers' inherited environment while they start: a nanny
    writes it into its own process's ``os.environ``, so after any plain ``LocalCluster`` of this
    process every later worker would inherit it (restored afterwards)."""
    import dask
    from dask.distributed import LocalCluster

    saved = os.environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    try:
        with dask.config.set({MALLOC_TRIM_KEY: None}):
            return LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=True, **kw)
    finally:
        if saved is not None:
            os.environ["MALLOC_TRIM_THRESHOLD_"] = saved


def warn_trimmed_workers(client) -> list[str]:
    """Warn (once per call) when workers of ``client`` run with ``MALLOC_TRIM_THRESHOLD_`` set, as
    Dask's nanny sets it (:data:`MALLOC_TRIM_KEY`); returns their addresses."""
    try:
        env = client.run(_trim_threshold)
    except Exception:  # noqa: BLE001 - a cluster that cannot run a probe just gets no advice
        return []
    slow = sorted(w for w, v in env.items() if v is not None)
    if slow:
        log.warning("%d of %d Dask workers run with MALLOC_TRIM_THRESHOLD_ set (Dask's nanny sets it), which "
                    "slows the kinematic kernels several times; start them with 'dask worker --no-nanny' or "
                    "the Dask setting %s: null (docs/maps.md)", len(slow), len(env), MALLOC_TRIM_KEY)
    return slow


def _trim_threshold():
    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


@contextlib.contextmanager
def local_scheduler(scheduler, workers: int):
    """``scheduler`` as :func:`run_tasks` takes it; ``"local"``: the address of a Dask ``LocalCluster``
    of ``workers`` single-thread processes for the context's lifetime (the solvers hold the GIL for
    much of an increment, so processes scale where threads may not), its logs quieted."""
    if not (isinstance(scheduler, str) and scheduler == "local"):
        yield scheduler
        return
    quiet = logging.getLogger("distributed")
    level = quiet.level
    quiet.setLevel(logging.WARNING)  # its start and stop are no news to the user
    cluster = local_cluster(workers, dashboard_address=":0", silence_logs=logging.WARNING)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()
        quiet.setLevel(level)


def run_tasks(fn: Callable, indices: Iterable[int], *, scheduler=None, workers: int = 1) -> Iterable:
    """The maps' executor for other work than map blocks (tube ensembles, :mod:`kiriskin.sim.ensemble`).

    ``fn(index=i)`` runs task ``i`` here and returns ``(i, result)``; ``fn(index=i, client=c)``
    submits it to a Dask client and returns the future of ``(i, result)``. Yields the pairs as
    they finish: in order on threads (``workers``, 1 = serial), in completion order on Dask
    (``scheduler``: an address or a ``dask.distributed.Client``, as :func:`run` takes).
    """
    client, own_client = _client_for(scheduler)
    try:
        yield from _executor_map(fn, indices, workers=int(workers), client=client)
    finally:
        if own_client:
            client.close()


def _indexed(fn: Callable, index: int) -> tuple:
    return index, fn(index)


def run_indexed(fn: Callable[[int], object], n: int, *, scheduler=None, workers: int = 1,
                on_result: Callable[[int, object, int], None] | None = None) -> list:
    """``[fn(0), …, fn(n - 1)]`` on the maps' executor: ``workers`` local threads (1: serial), or a Dask
    ``scheduler`` (an address or a client, as :func:`run_tasks` takes; ``"local"``: a LocalCluster of
    ``workers`` processes for the call, :func:`local_scheduler`), where ``fn`` goes to the workers
    pickled. ``on_result(i, result, done)`` (``done``: how many have finished) is called as each
    finishes: in index order on threads, in completion order on Dask (the tube and strip ensembles,
    the foams of a drag)."""
    def task(index: int, client=None):
        if client is None:
            return _indexed(fn, index)
        return client.submit(_indexed, fn, index, pure=False)

    out = {}
    with local_scheduler(scheduler, int(workers)) as sched:
        for index, result in run_tasks(task, range(int(n)), scheduler=sched, workers=int(workers)):
            out[index] = result
            if on_result is not None:
                on_result(index, result, len(out))
    return [out[i] for i in range(int(n))]


def run(study: Study, store: str | Path | None = None, *, scheduler=None, workers: int | None = None,
        block_points: int | None = None, progress: bool | None = None,
        on_block: Callable[[int], None] | None = None, wait: bool = False):
    """Evaluate every point of ``study``; return the labelled Dataset.

    Parameters
    ----------
    study : Study
    store : path, optional
        A ``.zarr`` directory: results go there (resumable); the returned Dataset is
        opened lazily from it. Without it, everything is computed in memory.
    scheduler : str or dask.distributed.Client, optional
        Dask scheduler address (``"tcp://..."``) or a client: run the blocks as tasks.
    workers : int, optional
        Local threads when no scheduler is given (default: CPU count; 1 = serial).
    block_points : int, optional
        Points per block (memory per worker ≈ 250 bytes × ``block_points``); default the
        evaluator's (2¹⁹ for kinematics, 256 for mechanism maps). A store remembers its
        own block size; resuming uses it.
    progress : bool, optional
        Show a tqdm bar (default: on a terminal for ≥ 10⁶ points).
    on_block : callable, optional
        Called with each block index after it has finished (for monitoring and tests).
    wait : bool
        With a ``store`` that another run is writing: wait for it (default: refuse).

    Examples
    --------
    >>> from kiriskin.maps import presets
    >>> ds = run(presets.get("study-b").with_resolution(11), workers=1)
    >>> ds.sizes["l1"], ds.attrs["ties"]
    (11, 'l1 = l3; l2 = l4')
    """
    if block_points is None:
        block_points = _evaluator(study).block_points
    if int(block_points) < 1:
        raise KiriskinError(f"block_points must satisfy >= 1, got {block_points!r}")
    from kiriskin import limits

    limits.check("points", math.prod(study.shape), f"study {study.name!r}: the number of points")
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    client, own_client = _client_for(scheduler)
    try:
        if client is not None:
            warn_trimmed_workers(client)
        if store is None:
            return _run_memory(study, int(block_points), workers, client, progress, on_block)
        with target_lock(store, wait=wait):
            remove_leftovers(Path(store))
            return _run_store(study, Path(store), int(block_points), workers, client, progress, on_block)
    finally:
        if own_client:
            client.close()


def _task(study_json: str, block_points: int, store: str | None):
    def fn(index: int, client=None):
        if client is None:
            return _block_task(study_json, block_points, index, store)
        return client.submit(_block_task, study_json, block_points, index, store, pure=False)
    return fn


def _run_memory(study, block_points, workers, client, progress, on_block):
    variables = ev.variables(study)
    arrays = {k: np.empty(study.shape, dtype=v.dtype) for k, v in variables.items()}
    blocks = study.blocks(block_points)
    fn = _task(study.to_json(), block_points, None)
    with _progress_bar(study.size, progress, study.name) as bar:
        for index, res in _executor_map(fn, range(len(blocks)), workers=workers, client=client):
            for k, v in res.items():
                arrays[k][blocks[index]] = v
            bar.update(v.size)
            if on_block:
                on_block(index)
    return to_dataset(study, arrays)


def _run_store(study, path, block_points, workers, client, progress, on_block):
    if path.exists():
        block_points = _open_existing(study, path)
    else:
        _create_store(study, path, block_points)
    blocks = study.blocks(block_points)
    done = done_blocks(path)
    stale = verify_blocks(study, path, block_points, done)
    if stale.any():
        log.warning("%s: %d finished block(s) do not match their digest; computing them again", path, int(stale.sum()))
        done &= ~stale
    todo = [i for i in range(len(blocks)) if not done[i]]
    if len(todo) < len(blocks):
        log.info("%s: resuming, %d of %d blocks already done", path, len(blocks) - len(todo), len(blocks))
    sizes = [int(np.prod([s.stop - s.start for s in b])) for b in blocks]
    fn = _task(study.to_json(), block_points, str(path.resolve()))
    with _progress_bar(study.size, progress, study.name) as bar:
        bar.update(sum(sizes) - sum(sizes[i] for i in todo))
        for index, _ in _executor_map(fn, todo, workers=workers, client=client):
            bar.update(sizes[index])
            if on_block:
                on_block(index)
    return open_map(path)


def run_to_file(study: Study, out: str | Path, **kw) -> Path:
    """Run into ``out``: a ``.zarr`` store directly, or a ``.nc`` file via a resumable
    partial store ``out.partial.zarr`` that is removed once the NetCDF is written."""
    out = Path(out)
    if out.suffix == ".zarr":
        run(study, out, **kw)
        return out
    if out.suffix != ".nc":
        raise KiriskinError(f"out must satisfy 'ends in .nc or .zarr', got {str(out)!r}")
    from kiriskin import limits

    limits.check("points", math.prod(study.shape), f"study {study.name!r}: the number of points")
    partial = out.with_name(out.name + ".partial.zarr")
    with target_lock(out, wait=kw.get("wait", False)):
        remove_leftovers(out)
        ds = run(study, partial, **kw)
        save(ds, out)
        ds.close()
        shutil.rmtree(partial, ignore_errors=True)
        lock_path(partial).unlink(missing_ok=True)  # only runs holding the lock of ``out`` use it
    return out
