"""Layer 7, design-space sweeps: vehicle variants × operating points, locally or on a Dask cluster.

A sweep specification (a TOML file, :func:`load_spec`) names a base vehicle, the vehicle
parameters to vary (by their vehicle-file keys), two operating-point quantities (radius × speed,
steering input × speed, ...) and the outputs to keep; the full cross product of variants and
points is trimmed. The work is cut into *chunks* (one variant and a block of at most
``chunk_size`` of its points), each trimmed in one batched call of the trim engine, locally or as
tasks of a Dask cluster; the rows are the same either way. The output folder holds

``chunk-NNNNNN-HASH.parquet``
    One file per chunk, one row per point: ``variant``, ``point`` (index of the point within the
    variant), the varied parameters, the two point quantities, ``success``, ``reason`` (the
    outcome code), the outputs and ``message`` (why a point has no steady state, else empty).
    ``HASH`` is the start of the specification's hash. Every page carries a CRC-32 checksum.
``_manifest.json``
    The specification, its hash, the columns and every chunk's status, rows, SHA-256, failures,
    time and error; rewritten as each chunk finishes. A chunk file it does not list (a run killed
    in between, or the manifest gone) is trusted only after its page checksums pass.
``_results.csv``
    All chunks in one CSV file (on request).

The leading underscore keeps pyarrow and pandas from taking those two files for data, so the
folder reads as one dataset: ``pandas.read_parquet("results/")`` or :func:`read_results`.

Modules: :mod:`~handling.sweep.spec` (the specification), :mod:`~handling.sweep.chunks` (one
chunk), :mod:`~handling.sweep.storage` (the folder's files), :mod:`~handling.sweep.run` (running).
"""

from .chunks import ChunkOutput, ChunkTask, solve_chunk, worker_info
from .run import ChunkFailure, SweepResult, check_scheduler, run_sweep
from .spec import (DEFAULT_CHUNK_SIZE, DEFAULT_OUTPUTS, INSTALL_HINT, MAX_POINTS, MAX_VARIANTS, STABILITY_OUTPUTS,
                   STATE_OUTPUTS, Chunk, SweepSpec, load_spec, parse_spec, show_value)
from .storage import read_results
from .variations import Variation

__all__ = ["DEFAULT_CHUNK_SIZE", "DEFAULT_OUTPUTS", "INSTALL_HINT", "MAX_POINTS", "MAX_VARIANTS", "STABILITY_OUTPUTS",
           "STATE_OUTPUTS", "Chunk", "ChunkFailure", "ChunkOutput", "ChunkTask", "SweepResult", "SweepSpec",
           "Variation", "check_scheduler", "load_spec", "parse_spec", "read_results", "run_sweep", "show_value",
           "solve_chunk", "worker_info"]
