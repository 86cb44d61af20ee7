"""``ct_export RUN.mcap --topics GLOB... --format csv|parquet [--out DIR]``: flat tables.

One file per topic (``/sim/state_true`` -> ``sim_state_true.csv``), one row per message, in
log-time order. Decoded from the file's embedded ``ros2msg`` schemas by the tools' one reading
path (:func:`cable_transport_tools.mcap_io.read_records`), so recordings of other writers and of
older message versions export as they were recorded.

Columns: ``log_time_ns`` and ``publish_time_ns`` (the MCAP record's times [ns, system clock]),
then the message's fields, nested fields as dotted names (``header.stamp.sec``,
``payload.pose.position.x``). Arrays (fixed ``T[N]`` and sequences alike):

- CSV: expanded to one column per element, ``cable_tension[0]``, ``uavs[3].pose.position.x``;
  a topic whose messages have arrays of different lengths gets the columns of the longest,
  the shorter ones leaving those cells empty. Booleans are written ``true``/``false``; byte
  arrays (``uint8[]``/``byte[]``) are one hex-encoded cell.
- Parquet: kept as list columns (``cable_tension``: list<double>; ``uavs``: list of structs
  with their own nested fields), the types inferred by pyarrow from the values.

Bad input (missing file, not MCAP, truncated: with the ``ct_repair`` command, a topic glob that
matches nothing, a schema that cannot be decoded, an unknown format) is one line on stderr and
exit status 1.
"""
from __future__ import annotations

import argparse
import csv
import fnmatch
import sys
from pathlib import Path
from typing import Any, Iterable, Sequence

from mcap_ros2.decoder import McapROS2DecodeError

from .mcap_io import (READ_ERRORS, PathLike, RecordingError, check_recording, damaged,
                      read_records, summarize)

FORMATS = ("csv", "parquet")
TIME_COLUMNS = ("log_time_ns", "publish_time_ns")


def topic_file_name(topic: str, fmt: str) -> str:
    """``/sim/state_true`` -> ``sim_state_true.csv`` (``/`` -> ``_``, no leading ``_``)."""
    return (topic.strip("/").replace("/", "_") or "root") + "." + fmt


def match_topics(available: Iterable[str], patterns: Sequence[str]) -> list[str]:
    """Topics matching any of the globs, sorted. Raises RecordingError naming the first glob
    that matches nothing (and the topics there are)."""
    available = sorted(available)
    chosen: set[str] = set()
    for pat in patterns:
        hit = [t for t in available if fnmatch.fnmatchcase(t, pat)]
        if not hit:
            raise RecordingError(f"no topic matches {pat!r}; the recording has: {', '.join(available)}")
        chosen.update(hit)
    return sorted(chosen)


def _check_encodings(path: Path, topics: Sequence[str]) -> None:
    """Every chosen topic must be CDR with a ros2msg schema (what the tools decode)."""
    from mcap.reader import make_reader

    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    for ch in summary.channels.values() if summary is not None else ():
        if ch.topic not in topics:
            continue
        schema = summary.schemas.get(ch.schema_id)
        enc = schema.encoding if schema is not None else "no schema"
        if ch.message_encoding != "cdr" or enc != "ros2msg":
            name = schema.name if schema is not None else "?"
            raise RecordingError(f"{path}: topic {ch.topic} has schema {name!r} in {enc}/"
                                 f"{ch.message_encoding}, not ros2msg/cdr: cannot decode it "
                                 "(leave it out with --topics)")


_SCALAR, _BOOL, _BYTES, _ARRAY, _MSG = range(5)
_KINDS: dict[type, int] = {float: _SCALAR, int: _SCALAR, str: _SCALAR, bool: _BOOL,
                           bytes: _BYTES, bytearray: _BYTES, memoryview: _BYTES,
                           list: _ARRAY, tuple: _ARRAY}


def _kind(t: type) -> int:
    """What a value of type ``t`` is to the flatteners (cached per type: the checks were most
    of ct_export's time)."""
    k = _KINDS.get(t)
    if k is None:
        if hasattr(t, "__slots__") and hasattr(t, "_type"):
            k = _MSG
        elif t.__name__ == "ndarray":
            k = _ARRAY
        else:
            k = _SCALAR
        _KINDS[t] = k
    return k


def _is_msg(v: Any) -> bool:
    return _kind(type(v)) == _MSG


def flatten_csv(msg: Any, prefix: str = "", out: dict[str, Any] | None = None) -> dict[str, Any]:
    """Message -> {dotted name: scalar}, arrays expanded to ``name[i]`` (see module docstring)."""
    out = {} if out is None else out
    for name in type(msg).__slots__:
        _put_csv(getattr(msg, name), prefix + name, out)
    return out


def _put_csv(v: Any, key: str, out: dict[str, Any]) -> None:
    k = _KINDS.get(type(v))
    if k is None:
        k = _kind(type(v))
    if k == _SCALAR:
        out[key] = v
    elif k == _MSG:
        for name in type(v).__slots__:
            _put_csv(getattr(v, name), key + "." + name, out)
    elif k == _ARRAY:
        for i, x in enumerate(v):
            _put_csv(x, f"{key}[{i}]", out)
    elif k == _BOOL:
        out[key] = "true" if v else "false"
    else:
        out[key] = bytes(v).hex()


def flatten_nested(msg: Any, prefix: str = "", out: dict[str, Any] | None = None) -> dict[str, Any]:
    """Message -> {dotted name: scalar or list}: nested messages dotted, arrays kept as lists
    (arrays of messages as lists of dicts), for Parquet."""
    out = {} if out is None else out
    for name in type(msg).__slots__:
        v = getattr(msg, name)
        if _is_msg(v):
            flatten_nested(v, prefix + name + ".", out)
        else:
            out[prefix + name] = _plain(v)
    return out


def _plain(v: Any) -> Any:
    if _is_msg(v):
        return {name: _plain(getattr(v, name)) for name in type(v).__slots__}
    if isinstance(v, (bytes, bytearray)):
        return bytes(v)
    if isinstance(v, (list, tuple)) or type(v).__name__ == "ndarray":
        return [_plain(x) for x in v]
    return v


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    """Union of the rows' keys in first-seen order (time columns first)."""
    seen: dict[str, None] = dict.fromkeys(TIME_COLUMNS)
    for r in rows:
        for k in r:
            seen.setdefault(k, None)
    return list(seen)


def _write_csv(rows: list[dict[str, Any]], path: Path) -> None:
    cols = _columns(rows)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=cols, restval="")
        w.writeheader()
        w.writerows(rows)


def _write_parquet(rows: list[dict[str, Any]], path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    cols = _columns(rows)
    table = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows])
    pq.write_table(table, path)


def export(path: PathLike, topics: Sequence[str] = ("*",), fmt: str = "csv",
           out_dir: PathLike | None = None) -> dict[str, Path]:
    """Write one ``fmt`` file per topic matching ``topics`` (globs) into ``out_dir`` (default
    ``<RUN>_export/`` beside the recording); returns {topic: file}.

    Raises:
        RecordingError: bad input (see module docstring); ``str(err)`` is the line to show.
    """
    if fmt not in FORMATS:
        raise RecordingError(f"unknown format {fmt!r} (csv or parquet)")
    src = check_recording(path)
    if fmt == "parquet":
        try:
            import pyarrow.parquet  # noqa: F401
        except ImportError:
            raise RecordingError("--format parquet needs pyarrow (make setup installs it)") from None
    try:
        chosen = match_topics(summarize(src), topics)
        _check_encodings(src, chosen)
        flatten = flatten_csv if fmt == "csv" else flatten_nested
        rows: dict[str, list[dict[str, Any]]] = {t: [] for t in chosen}
        # file order (the cheaper read), then each topic sorted by log time (stable: ties stay
        # in file order, as the mcap reader's log-time order has them)
        for topic, log_ns, pub_ns, msg in read_records(src, chosen, log_time_order=False):
            row = {"log_time_ns": log_ns, "publish_time_ns": pub_ns}
            rows[topic].append(flatten(msg, "", row))
        for r in rows.values():
            r.sort(key=lambda row: row["log_time_ns"])
    except RecordingError:
        raise
    except McapROS2DecodeError as err:  # a ros2msg schema text it cannot parse or apply
        raise RecordingError(f"{src}: cannot decode with its embedded schema ({err})") from None
    except READ_ERRORS as err:
        raise damaged(src, err) from None
    out = Path(out_dir) if out_dir is not None else src.with_name(src.stem + "_export")
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    for topic in chosen:
        target = out / topic_file_name(topic, fmt)
        (_write_csv if fmt == "csv" else _write_parquet)(rows[topic], target)
        written[topic] = target
    return written


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="ct_export", description=__doc__.split("\n")[0].strip("`"))
    ap.add_argument("mcap", help="recording (.mcap)")
    ap.add_argument("--topics", nargs="+", default=["*"], metavar="GLOB",
                    help="topics to export (globs, e.g. '/sim/*'; default: every topic)")
    ap.add_argument("--format", default="csv", help="csv (default) or parquet")
    ap.add_argument("--out", type=Path, help="output directory (default: RUN_export/ beside RUN.mcap)")
    args = ap.parse_args(argv)
    try:
        written = export(args.mcap, args.topics, args.format, args.out)
    except RecordingError as err:
        print(f"ct_export: {err}", file=sys.stderr)
        return 1
    for topic, f in written.items():
        print(f"  {topic} -> {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
