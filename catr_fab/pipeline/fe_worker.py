"""A process that solves tubes for :mod:`catr_fab.pipeline.fe_runs` (docs/stiffness.md §3).

``python -m catr_fab.pipeline.fe_worker`` reads pickled jobs ``(name, tube, length, level, kind,
meshes)`` from its standard input, one after the other, and answers each with a pickled
``("ok", record)`` or ``("error", exception)`` on the standard output it had when it started.
It then points file descriptor 1 at the standard error, so that nothing a library prints can
reach the answers.  It ends at the end of its input.

Why a fresh interpreter and not ``multiprocessing``: CHOLMOD's GNU OpenMP does not survive a
fork (a child forked from a process that had factorised waited for ever in its own first
factorisation), and ``spawn``/``forkserver`` children run the caller's ``__main__`` again, which a
script without a main guard cannot take.  A plain subprocess has neither problem.

``python -m catr_fab.pipeline.fe_worker R,W [R,W ...]`` is the same process and, once it has
imported what a solve needs (:data:`PRELOAD`), forks one more solver per pair of file
descriptors it was handed: each reads its jobs from ``R`` and answers on ``W``.  The fork comes
before any factorisation, so no OpenMP team exists yet, and the children share the imports'
memory instead of importing (0.9 CPU s a process) again.  The first process waits for its
children before it ends.
"""

from __future__ import annotations

import os
import pickle
import sys

__all__ = ["THREAD_ENV", "MALLOC_TUNABLES", "PRELOAD", "worker_env", "solve", "serve", "main"]

#: Environment of a solving process, set before it starts (libgomp reads it once, when it loads).
#: CHOLMOD 3 (SuiteSparse 5) asks for four OpenMP threads in the scatter loops of its
#: supernodal factorisation (``num_threads(CHOLMOD_OMP_NUM_THREADS)``), which overrides the
#: ``omp_set_num_threads(1)`` of :func:`threadpoolctl.threadpool_limits`; only the thread limit
#: caps it.  Without it each factorisation woke three threads per supernode: on the proximal
#: outer tube 267k context switches, 0.6 s of system time per factorisation and 1.7 s instead of
#: 0.85 s.  The loops copy and scatter, so the factor is the same to the bit.
#: ``OPENBLAS_NUM_THREADS=1``: both OpenBLAS builds (numpy's and the system's that CHOLMOD links)
#: start no thread pool when they load, so the first process forks its solvers with no thread
#: but its own (:func:`solve` holds BLAS to one thread all the same).
THREAD_ENV = {"OMP_THREAD_LIMIT": "1", "OPENBLAS_NUM_THREADS": "1"}

#: glibc's allocator settings for a solving process (``GLIBC_TUNABLES``, read once at start;
#: :func:`worker_env` puts any the caller set after these, so the caller's win).  A tube's solve
#: allocates and frees about 2 GB in blocks of 1–250 MB (CHOLMOD's factor and workspace, the
#: sparse products of the assembly and the reduction).  By default every block above glibc's
#: mmap threshold is fresh memory from the kernel, touched page by page: 480k page faults and
#: 2.0–2.8 s of system time for the paper design's four tubes.  ``hugetlb=1`` backs the large
#: blocks with transparent huge pages (the kernel's ``madvise`` mode; a no-op where they are
#: off), and a fixed 32 MiB threshold keeps the blocks below it in the heap
#: for reuse instead of returning them: 62k faults and 1.2–1.7 s, the peak resident memory
#: 670 MB against 650 (a 128 MiB threshold kept more and peaked at 720–770 MB, over the
#: 700 MB bar).  How memory is placed does not change the arithmetic: the records are the
#: same to the bit (benchmarks/README.md, "FE stiffness").
MALLOC_TUNABLES = "glibc.malloc.hugetlb=1:glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=33554432"


def worker_env(environ) -> dict:
    """The environment of a solving process: ``environ`` with :data:`THREAD_ENV` and
    :data:`MALLOC_TUNABLES` (before any ``GLIBC_TUNABLES`` of ``environ``, which therefore win)."""
    env = {**environ, **THREAD_ENV}
    given = environ.get("GLIBC_TUNABLES")
    env["GLIBC_TUNABLES"] = MALLOC_TUNABLES + (":" + given if given else "")
    return env


def solve(job) -> dict:
    """One tube's :func:`~catr_fab.physics.fe.tube_stiffness`, with one BLAS and OpenMP thread.

    The processes share the cores with each other and with the rest of a build.  CHOLMOD's
    OpenBLAS (the system's, not numpy's) otherwise starts a thread per core that spins while it
    waits: two solving processes on two cores then spent 9 s of system time in a 13 s run, and
    with one thread each the same run took 11 s (benchmarks/README.md, "FE stiffness").  One
    thread also makes the record the same to the bit on any machine: a threaded BLAS sums in an
    order that depends on its number of threads, which moved the last digits.  CHOLMOD's own
    OpenMP loops are held to one thread by :data:`THREAD_ENV`, which the caller sets.
    """
    import sksparse.cholmod  # noqa: F401 - loaded first: the limits reach only the libraries already loaded
    from threadpoolctl import threadpool_limits

    from catr_fab.physics.fe import tube_stiffness

    name, tube, length, level, kind, meshes = job
    with threadpool_limits(limits=1):
        return tube_stiffness(tube, length, level, name=name, kind=kind, meshes=meshes)


#: Modules a solve imports, loaded before the solvers fork (any left out is imported by each
#: solver when it first needs it: slower, never wrong).
PRELOAD = ("sksparse.cholmod", "threadpoolctl", "scipy.sparse", "scipy.spatial", "skfem", "gmsh",
           "catr_fab.physics.fe.stiffness", "catr_fab.physics.fe.homogenise", "catr_fab.physics.fe.elasticity",
           "catr_fab.physics.fe.cell", "catr_fab.physics.fe.volume", "catr_fab.physics.fe.summary")


def serve(jobs, answers) -> None:
    """Answer every pickled job of the binary stream ``jobs`` on ``answers`` until its end."""
    while True:
        try:
            job = pickle.load(jobs)
        except EOFError:
            return
        try:
            answer = ("ok", solve(job))
        except Exception as exc:  # noqa: BLE001 - handed to the caller, which raises it
            answer = ("error", exc)
        pickle.dump(answer, answers, protocol=pickle.HIGHEST_PROTOCOL)
        answers.flush()


def main(argv: list[str] | None = None) -> None:
    import importlib

    pairs = [tuple(int(fd) for fd in a.split(",")) for a in (sys.argv[1:] if argv is None else argv)]
    for name in PRELOAD:
        importlib.import_module(name)
    handed = [fd for pair in pairs for fd in pair]
    children = []
    for read, write in pairs:
        pid = os.fork()
        if pid == 0:  # a further solver: its own pipes only, and nothing a library prints reaches them
            status = 1
            try:
                for fd in handed:
                    if fd not in (read, write):
                        os.close(fd)
                os.dup2(2, 1)
                os.close(0)
                sys.stdout = sys.stderr
                serve(os.fdopen(read, "rb"), os.fdopen(write, "wb"))
                status = 0
            except BaseException:  # noqa: BLE001 - reported here; the caller sees the end of the answers
                import traceback

                traceback.print_exc()
            finally:
                os._exit(status)
        children.append(pid)
    for fd in handed:
        os.close(fd)
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    try:
        serve(sys.stdin.buffer, answers)
    finally:
        for pid in children:
            os.waitpid(pid, 0)


if __name__ == "__main__":
    main()
