"""Logging and Parquet helpers shared by the workflow scripts (no plotting imports)."""

import json
import logging
import sys

import pyarrow as pa
import pyarrow.parquet as pq


def read_meta(path, key=b"lga"):
    """JSON metadata stored under `key` in a Parquet file's schema ({} if absent)."""
    raw = (pq.read_schema(path).metadata or {}).get(key)
    return json.loads(raw) if raw else {}


def write_table(frame, path, meta, key=b"lga_sweep"):
    """Write a data frame to Parquet with JSON metadata under `key`."""
    table = pa.Table.from_pandas(frame, preserve_index=False)
    metadata = {**(table.schema.metadata or {}), key: json.dumps(meta).encode()}
    pq.write_table(table.replace_schema_metadata(metadata), path)


def log_to(snakemake):
    """Send logging, warnings and an uncaught exception of a script job to its log file."""
    logging.basicConfig(
        filename=snakemake.log[0] if snakemake.log else None,
        level=logging.INFO,
        format="%(asctime)s %(levelname)s %(message)s",
        force=True,
    )
    logging.captureWarnings(True)

    def log_exception(kind, value, tb):
        logging.getLogger().error("failed", exc_info=(kind, value, tb))
        sys.__excepthook__(kind, value, tb)

    sys.excepthook = log_exception
