"""Normalising many prior takes at once on the batch's Dask cluster (``prior build/add --workers``).

Each source take is one task (read through the guarded loader, normalised into a chunk); the
chunks come back to this process, which writes the database as usual (atomically, in the
order of the sources), so a database built on a cluster equals one built here.
"""

from __future__ import annotations

from pathlib import Path

from mocapfill_gui.cli.batch_run import Cluster
from mocapfill_gui.engine.prior import Mapper, Results, normalise_file


def cluster_mapper(cluster: Cluster) -> Mapper:
    def mapper(files: list[Path], labels: list[str], root: tuple[str, ...], against: str) -> Results:
        from dask.distributed import as_completed

        futures = {cluster.client.submit(normalise_file, p, labels, root, against, key=f"normalise-{i}-{p.name}",
                                         retries=1, pure=False): i for i, p in enumerate(files)}  # fmt: skip
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        except KeyboardInterrupt:
            cluster.client.cancel(list(futures))
            raise

    return mapper
