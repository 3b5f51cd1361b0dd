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
"""

from __future__ import annotations

import os
import pickle
import sys

__all__ = ["THREAD_ENV", "solve", "main"]

#: Environment of a solving process, set before it starts (libgomp reads it once, when it loads).
#: CHOLMOD 3 (SuiteSparse 5) asks for four OpenMP threads in the scatter loops of its
#: supernodal factorisation (``num_threads(CHOLMOD_OMP_NUM_THREADS)``), which overrides the
#: ``omp_set_num_threads(1)`` of :func:`threadpoolctl.threadpool_limits`; only the thread limit
#: caps it.  Without it each factorisation woke three threads per supernode: on the proximal
#: outer tube 267k context switches, 0.6 s of system time per factorisation and 1.7 s instead of
#: 0.85 s.  The loops copy and scatter, so the factor is the same to the bit.
THREAD_ENV = {"OMP_THREAD_LIMIT": "1"}


def solve(job) -> dict:
    """One tube's :func:`~catr_fab.physics.fe.tube_stiffness`, with one BLAS and OpenMP thread.

    The processes share the cores with each other and with the rest of a build.  CHOLMOD's
    OpenBLAS (the system's, not numpy's) otherwise starts a thread per core that spins while it
    waits: two solving processes on two cores then spent 9 s of system time in a 13 s run, and
    with one thread each the same run took 11 s (benchmarks/README.md, "Finite elements").  One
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


def main() -> None:
    answers = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    jobs = sys.stdin.buffer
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


if __name__ == "__main__":
    main()
