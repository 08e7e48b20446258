"""Parquet and JSON output: every file is written to a temporary name and renamed.

A reader therefore sees either the whole file or none of it; a part left by a
killed process is at worst a stray ``*.tmp`` that :func:`remove_stale_temp` clears.
"""
from __future__ import annotations

import errno
import json
import math
import os
import shutil
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from entryguide.errors import OutputError

TMP_SUFFIX = ".tmp"
#: folder levels an output path may have (pathlib's mkdir recurses once per missing level)
MAX_PATH_LEVELS = 256


def check_output_path(path, option: str = "\u2039out\u203a") -> None:
    """An output path too long or too deep to create is an OutputError, raised before anything runs."""
    text = os.fspath(path)
    levels = len(Path(text).parts)
    if levels > MAX_PATH_LEVELS or len(text) > 4000:
        raise OutputError(errno.ENAMETOOLONG, f"{option}: a path of {levels} levels and {len(text)} characters is too deep or too "
                          f"long (at most {MAX_PATH_LEVELS} levels, 4000 characters)")


def make_folder(folder: Path, option: str = "\u2039out\u203a") -> None:
    """``mkdir -p`` of an output folder; an OutputError naming ``option`` if it cannot be made."""
    check_output_path(folder, option)
    try:
        Path(folder).mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(exc.errno, f"{option}: cannot create {folder}: {exc.strerror or exc}") from None


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def _replacing(path: Path):
    """Yield a temporary name beside ``path``; on success it is fsynced and renamed to ``path``."""
    path = Path(path)
    tmp = path.with_name(path.name + f".{os.getpid()}{TMP_SUFFIX}")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        yield tmp
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _fsync_dir(path.parent)
    except BaseException as exc:
        try:
            tmp.unlink()
        except OSError:
            pass
        if isinstance(exc, OSError) and not isinstance(exc, OutputError):
            raise OutputError(exc.errno, f"cannot write {path}: {exc.strerror or exc}") from None
        raise


def _atomic(path: Path, write) -> Path:
    with _replacing(path) as tmp:
        write(tmp)
    return Path(path)


def columns_table(columns: dict) -> pa.Table:
    """An arrow table of named columns: numpy arrays (zero-copy for numbers; object arrays of str as
    strings) or a str repeated to the columns' length; the same schema pandas gives the same frame, at
    a tenth of its cost (a campaign's parts are written this way, from the kernels' arrays)."""
    n = next(len(v) for v in columns.values() if not isinstance(v, str))
    arrays = [pa.array([v] * n, pa.large_string()) if isinstance(v, str)
              else pa.array(v, pa.large_string()) if np.asarray(v).dtype == object else pa.array(np.asarray(v))
              for v in columns.values()]
    return pa.Table.from_arrays(arrays, names=list(columns))


def write_parquet(df: pd.DataFrame | pa.Table, path: str | Path, metadata: dict | None = None) -> Path:
    """Write ``df`` (a DataFrame, or an arrow table) to ``path`` atomically (zstd), with optional key/value
    metadata."""
    table = df if isinstance(df, pa.Table) else pa.Table.from_pandas(df, preserve_index=False)
    if metadata:
        meta = dict(table.schema.metadata or {})
        meta.update({k.encode(): json.dumps(v).encode() for k, v in metadata.items()})
        table = table.replace_schema_metadata(meta)
    return _atomic(Path(path), lambda tmp: pq.write_table(table, tmp, compression="zstd"))


def read_parquet(path: str | Path, columns: list[str] | None = None,
                 categories: list[str] | None = None) -> pd.DataFrame:
    """Read a parquet file, or only ``columns`` of it (raises on a truncated or corrupted file);
    the string columns named in ``categories`` become pandas categoricals (a few bytes a row)."""
    return read_table(path, columns, categories).to_pandas()


def iter_parquet(path: str | Path, columns: list[str], categories: list[str] | None = None,
                 batch_rows: int = 65_536):
    """The rows of a parquet file as DataFrames of ``columns``, ``batch_rows`` at a time, in order
    (``categories`` as categoricals): a file of any length is read in flat memory."""
    reader = pq.ParquetFile(path, read_dictionary=categories)
    for batch in reader.iter_batches(batch_size=batch_rows, columns=columns):
        yield batch.to_pandas()


def read_table(path: str | Path, columns: list[str] | None = None, categories: list[str] | None = None) -> pa.Table:
    """Read a parquet file (or ``columns`` of it) as an arrow table, metadata included (``categories``:
    string columns read dictionary-encoded).  One file, no dataset discovery: 2 ms for a small part,
    where ``pq.read_table`` takes 3.3."""
    with pq.ParquetFile(path, read_dictionary=categories) as f:
        return f.read(columns=columns)


ROW_GROUP_ROWS = 16_384  # rows per row group of a file written by parquet_appender (its memory: ~1 kB a row)


def _as_type(column, type_):
    """``column`` cast to ``type_`` (itself when it has that type already: a cast costs even then)."""
    return column if column.type == type_ else column.cast(type_)


@contextmanager
def parquet_appender(path: str | Path, schema: pa.Schema, metadata: dict | None = None,
                     row_group_rows: int = ROW_GROUP_ROWS):
    """Write one parquet file of ``schema`` from arrow tables appended one at a time, atomically;
    yields ``append(table)``.

    Memory holds at most one row group: a file of any length is written in flat memory.  A table
    lacking some of the schema's columns gets them as nulls (NaN once read into pandas); the
    file's key/value metadata is ``metadata``.
    """
    schema = pa.schema(list(schema), metadata={k.encode(): json.dumps(v).encode() for k, v in (metadata or {}).items()})
    with _replacing(Path(path)) as tmp:
        writer = pq.ParquetWriter(tmp, schema, compression="zstd")
        buffer: list[pa.Table] = []  # contiguous blocks of the row group being gathered
        small: list[pa.Table] = []  # the tables appended since the last block (each has its own buffers)
        rows = 0

        def gather() -> None:
            nonlocal small
            if small:
                buffer.append(pa.concat_tables(small).combine_chunks())
                small = []

        def flush() -> None:
            nonlocal buffer, rows
            gather()
            if buffer:
                writer.write_table(pa.concat_tables(buffer), row_group_size=row_group_rows)
                buffer, rows = [], 0

        def append(table: pa.Table) -> None:
            nonlocal rows
            have = set(table.column_names)
            columns = [_as_type(table.column(f.name), f.type) if f.name in have else pa.nulls(table.num_rows, f.type)
                       for f in schema]
            small.append(pa.Table.from_arrays(columns, schema=schema))
            rows += table.num_rows
            if len(small) >= 32:
                gather()
            if rows >= row_group_rows:
                flush()

        try:
            yield append
            flush()
        finally:
            writer.close()


def parquet_metadata(path: str | Path) -> dict:
    """The JSON key/value metadata written by :func:`write_parquet`."""
    meta = pq.read_schema(path).metadata or {}
    out = {}
    for k, v in meta.items():
        if k == b"pandas":
            continue
        try:
            out[k.decode()] = json.loads(v)
        except ValueError:
            continue
    return out


def _json_safe(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None if math.isnan(obj) else ("inf" if obj > 0 else "-inf")
    if isinstance(obj, dict):
        return {k: _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    return obj


def write_json(obj, path: str | Path) -> Path:
    """Write ``obj`` as indented JSON atomically (non-finite floats as "inf"/null)."""
    text = json.dumps(_json_safe(obj), indent=2, sort_keys=False) + "\n"
    return _atomic(Path(path), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def copy_file(source: str | Path, path: str | Path) -> Path:
    """Copy ``source`` to ``path`` atomically (the copy appears whole or not at all)."""
    return _atomic(Path(path), lambda tmp: shutil.copyfile(source, tmp))


def write_text(text: str, path: str | Path) -> Path:
    """Write a text file atomically."""
    return _atomic(Path(path), lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def read_json(path: str | Path):
    """Read JSON written by :func:`write_json` ("inf" strings back to floats)."""

    def back(o):
        if isinstance(o, dict):
            return {k: back(v) for k, v in o.items()}
        if isinstance(o, list):
            return [back(v) for v in o]
        if o == "inf":
            return math.inf
        if o == "-inf":
            return -math.inf
        return o

    return back(json.loads(Path(path).read_text(encoding="utf-8")))


def _toml_scalar(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v)  # JSON string escapes are valid TOML basic-string escapes
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_scalar(x) for x in v) + "]"
    return str(v)


def dumps_toml(data: dict, header: str = "") -> str:
    """TOML text of nested dicts of scalars and lists (what ``tomllib`` reads back)."""
    lines = [f"# {header}"] if header else []

    def table(prefix: str, values: dict) -> None:
        scalars = {k: v for k, v in values.items() if not isinstance(v, dict)}
        if prefix and (scalars or not values):
            lines.append(f"\n[{prefix}]")
        lines.extend(f"{k} = {_toml_scalar(v)}" for k, v in scalars.items())
        for k, v in values.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}" if prefix else k, v)

    table("", data)
    return "\n".join(lines) + "\n"


def remove_stale_temp(folder: str | Path) -> int:
    """Delete ``*.tmp`` files left below ``folder`` by a killed writer; returns how many."""
    n = 0
    for p in Path(folder).rglob(f"*{TMP_SUFFIX}"):
        try:
            p.unlink()
            n += 1
        except OSError:
            pass
    return n
