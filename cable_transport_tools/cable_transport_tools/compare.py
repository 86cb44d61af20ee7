"""Two runs side by side (``ct_report --compare A.mcap B.mcap``) and the self-contained HTML
page of one run or of a comparison (``--html``).

The comparison puts both summaries (the one implementation in :mod:`.report`) in one table
with B - A where both are numbers, and adds what only a pair has: how far the payload
trajectories are apart on the ticks both runs have (TRUE states, paired by tick), and
figures with both runs on the same axes (payload position error; desired tension range
against the lambda = 0 baseline; the state -> last command latency).

The HTML page embeds every figure as a base64 PNG: one file to mail or attach.
"""
from __future__ import annotations

import base64
import html
import io
from pathlib import Path
from typing import Any, Optional

import numpy as np

from .report import summarize, table_rows, tracking_errors, latencies_ms, write_figures
from .runlog import RunLog, load_run


def trajectory_difference(a: RunLog, b: RunLog) -> dict[str, Any]:
    """|p_A - p_B| of the TRUE payload position on the ticks both runs have [m]."""
    if a.state_true is None or b.state_true is None:
        return {'common_ticks': 0, 'max_m': None, 'median_m': None, 'final_m': None}
    ia = {int(k): j for j, k in enumerate(a.state_true.tick)}
    pairs = [(ia[int(k)], j) for j, k in enumerate(b.state_true.tick) if int(k) in ia]
    if not pairs:
        return {'common_ticks': 0, 'max_m': None, 'median_m': None, 'final_m': None}
    ja, jb = (np.array(x) for x in zip(*pairs))
    d = np.linalg.norm(a.state_true.p_W[ja] - b.state_true.p_W[jb], axis=1)
    return {'common_ticks': len(pairs), 'max_m': float(d.max()), 'median_m': float(np.median(d)),
            'final_m': float(d[-1])}


def compare(a_path: Path, b_path: Path, warmup_s: float = 1.0) -> dict[str, Any]:
    """Both summaries and the pair's own figures (JSON-serialisable)."""
    ra, rb = load_run(a_path), load_run(b_path)
    return {'a': summarize(ra, warmup_s), 'b': summarize(rb, warmup_s),
            'trajectory_difference': trajectory_difference(ra, rb), '_runs': (ra, rb)}


def _num(text: str) -> Optional[float]:
    try:
        return float(text.split()[0])
    except (ValueError, IndexError):
        return None


def compare_rows(c: dict[str, Any]) -> list[tuple[str, str, str, str]]:
    """(label, A, B, B - A) rows."""
    rb = dict(table_rows(c['b']))
    rows = []
    for label, va in table_rows(c['a']):
        if label == 'note':
            continue
        vb = rb.get(label, 'n/a')
        na, nb = _num(va), _num(vb)
        unit = va.split()[1] if na is not None and len(va.split()) == 2 else ''
        delta = f'{nb - na:+.3g} {unit}'.strip() if na is not None and nb is not None else ''
        rows.append((label, va, vb, delta))
    td = c['trajectory_difference']
    if td['common_ticks']:
        rows.append(('payload A vs B (true, same tick)',
                     f"max {1e3 * td['max_m']:.2f} mm", f"median {1e3 * td['median_m']:.2f} mm",
                     f"{td['common_ticks']} ticks"))
    return rows


def format_compare(c: dict[str, Any], width: int = 36) -> str:
    """The comparison as text; cells longer than ``width`` are cut (the JSON has them whole)."""
    cut = lambda v: v if len(v) <= width else v[:width - 3] + '...'  # noqa: E731
    rows = [('', f"A: {c['a']['file']}", f"B: {c['b']['file']}", 'B - A')] + compare_rows(c)
    rows = [(r[0],) + tuple(cut(v) for v in r[1:]) for r in rows]
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    return '\n'.join('  ' + '  '.join(f'{r[i]:<{w[i]}}' for i in range(4)).rstrip() for r in rows)


def compare_figures(c: dict[str, Any]) -> list[tuple[str, bytes]]:
    """(title, PNG bytes) of the pair's figures."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    ra, rb = c['_runs']
    out = []
    fig, axs = plt.subplots(3, 1, figsize=(8, 9))
    for run, name, color in ((ra, 'A', 'C0'), (rb, 'B', 'C1')):
        t, e_p, _, _ = tracking_errors(run)
        axs[0].plot(t, 1e3 * e_p, color=color, lw=0.9, label=f'{name}: {run.path.name}')
        if len(run.ten_t):
            for data, style, what in ((run.tension.max(axis=1), '-', 'max t_d'),
                                      (run.tension.min(axis=1), '--', 'min t_d'),
                                      (run.tension_baseline.min(axis=1), ':', 'baseline min')):
                axs[1].plot(run.ten_t, data, style, color=color, lw=0.8, label=f'{name} {what}')
        lat = latencies_ms(run)
        if lat.size:
            axs[2].hist(lat, bins=60, histtype='step', color=color, label=name)
    axs[0].set_ylabel('payload pos. err. [mm]'), axs[0].set_xlabel('sim time [s]')
    axs[1].set_ylabel('tension [N]'), axs[1].set_xlabel('sim time [s]')
    axs[2].set_xlabel('state -> last command latency [ms]'), axs[2].set_ylabel('ticks')
    for a in axs:
        a.grid(alpha=0.3)
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=7)
    fig.tight_layout()
    out.append(('A vs B: errors, tensions (distribution vs baseline), latency', _png(fig)))
    plt.close(fig)
    return out


def _png(fig: Any) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format='png', dpi=100, bbox_inches='tight')
    return buf.getvalue()


def _img(title: str, png: bytes) -> str:
    data = base64.b64encode(png).decode('ascii')
    return (f'<figure><img alt="{html.escape(title)}" src="data:image/png;base64,{data}">'
            f'<figcaption>{html.escape(title)}</figcaption></figure>')


_CSS = ('body{font-family:sans-serif;max-width:1000px;margin:2em auto}table{border-collapse:'
        'collapse}td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}img{max-width:100%}')


def _page(title: str, body: list[str]) -> str:
    return (f'<!DOCTYPE html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>'
            f'<style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>'
            + '\n'.join(body) + '</body></html>\n')


def _table(rows: list[tuple[str, ...]], header: Optional[tuple[str, ...]] = None) -> str:
    head = ('<tr>' + ''.join(f'<th>{html.escape(h)}</th>' for h in header) + '</tr>') if header else ''
    return '<table>' + head + ''.join(
        '<tr>' + ''.join(f'<td>{html.escape(str(v))}</td>' for v in r) + '</tr>' for r in rows) + '</table>'


def _figure_files(run: RunLog) -> list[tuple[str, bytes]]:
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        paths = write_figures(run, Path(d) / 'fig')
        return [(p.name.split('.', 1)[1].rsplit('.', 1)[0], p.read_bytes()) for p in paths]


def write_html(path: Path, out: Path, warmup_s: float = 1.0) -> Path:
    """The self-contained page of one run: summary table, notes, every figure."""
    run = load_run(path)
    s = summarize(run, warmup_s)
    body = [_table(table_rows(s))] + [_img(t, png) for t, png in _figure_files(run)]
    out.write_text(_page(f'Run {path.name} ({s.get("scenario")})', body), encoding='utf-8')
    return out


def write_compare_html(c: dict[str, Any], out: Path) -> Path:
    """The self-contained page of a comparison (table, the pair's figures, each run's)."""
    ra, rb = c['_runs']
    body = [_table(compare_rows(c), ('', f"A: {c['a']['file']}", f"B: {c['b']['file']}", 'B - A'))]
    body += [_img(t, png) for t, png in compare_figures(c)]
    for name, run in (('A', ra), ('B', rb)):
        body += [f'<h2>{name}: {html.escape(run.path.name)}</h2>']
        body += [_img(f'{name}: {t}', png) for t, png in _figure_files(run)]
    out.write_text(_page(f"{c['a']['file']} vs {c['b']['file']}", body), encoding='utf-8')
    return out


def json_safe(c: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in c.items() if not k.startswith('_')}
