"""Write the reproduction table of the documentation from the committed reports.

``docs/conf.py`` calls :func:`write` at the start of every build; it reads the
JSON reports under ``reports/`` (``reports/*.json`` and ``reports/*/*.json``)
and writes an reStructuredText fragment that ``docs/reproduction.rst``
includes. It never fails on missing or unexpected files: without reports the
fragment says they are not generated yet; a report without comparison
records is listed by name.

A report contributes comparison records from a list under one of the keys
``comparisons``, ``paper_comparison`` or ``reproduction`` (at top level or
inside ``paper``), each a mapping with some of

``quantity`` / ``name``
    What is compared (``u_min``, ``nu_plus``, ...).
``where`` / ``source`` / ``table``
    Where the paper prints it (``Table II, R2, T = 1.7 s``).
``paper`` / ``printed``
    The printed value.
``toolkit`` / ``computed`` / ``value``
    The toolkit's value (a number, or a mapping of variants such as
    ``{"as printed": ..., "sound reading": ...}``).
``unit``
    Its unit.
``status`` / ``verdict``
    ``reproduced``, ``differs``, ``not reproduced``, ...
``note`` / ``reason``
    Why it differs, or how it was read.

Run it by hand as ``python docs/reproduction_table.py [REPORTS_DIR] [OUT]``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any, Iterable

_KEYS = ("comparisons", "paper_comparison", "reproduction")
_FIELDS = {
    "quantity": ("quantity", "name", "label", "key"),
    "where": ("where", "source", "table", "paper_ref"),
    "paper": ("paper", "printed", "paper_value"),
    "toolkit": ("toolkit", "computed", "value", "ours", "toolkit_value"),
    "unit": ("unit", "units"),
    "status": ("status", "verdict", "result"),
    "note": ("note", "reason", "explanation", "comment"),
}


def _first(record: dict[str, Any], names: Iterable[str]) -> Any:
    for name in names:
        if name in record and record[name] is not None:
            return record[name]
    return None


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.4g}"
    if isinstance(value, dict):
        return "; ".join(f"{k}: {_fmt(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _cell(text: str) -> str:
    """One list-table cell: a single line, with rST-active characters neutralised."""
    text = " ".join(str(text).split())
    text = text.replace("\\", "\\\\").replace("*", "\\*").replace("`", "\\`").replace("|", "\\|")
    if text.startswith(("-", "+", "#", "=")):
        text = "\\" + text
    return text or " "


def records_of(data: Any) -> list[dict[str, str]] | None:
    """The comparison records of one parsed report (``None`` if it has none)."""
    if not isinstance(data, dict):
        return None
    found = None
    for container in (data, data.get("paper") if isinstance(data.get("paper"), dict) else {}):
        for key in _KEYS:
            if isinstance(container.get(key), list):
                found = container[key]
                break
        if found is not None:
            break
    if found is None:
        return None
    rows = []
    for record in found:
        if not isinstance(record, dict):
            continue
        rows.append({field: _fmt(_first(record, names)) for field, names in _FIELDS.items()})
    return rows


def _report_files(reports: Path) -> list[Path]:
    if not reports.is_dir():
        return []
    return sorted(set(reports.glob("*.json")) | set(reports.glob("*/*.json")))


def _table(rows: list[dict[str, str]]) -> list[str]:
    lines = [
        ".. list-table::",
        "   :header-rows: 1",
        "   :widths: 14 18 10 18 8 12 20",
        "",
        "   * - quantity",
        "     - where in the paper",
        "     - paper",
        "     - toolkit",
        "     - unit",
        "     - status",
        "     - note",
    ]
    for row in rows:
        cells = [row["quantity"], row["where"], row["paper"], row["toolkit"], row["unit"], row["status"], row["note"]]
        lines.append(f"   * - {_cell(cells[0])}")
        lines += [f"     - {_cell(c)}" for c in cells[1:]]
    return lines + [""]


def render(reports: Path, root: Path | None = None) -> str:
    """The reStructuredText fragment for the reports under ``reports``."""
    root = root or reports.parent
    files = _report_files(reports)
    if not files:
        return "\n".join([
            ".. note::",
            "",
            "   The reports are not generated yet (no JSON file under ``reports/``).",
            "   Generate them with, for example,",
            "   ``python -m feasibility.report --robot iiwa14 --format json --out reports/iiwa14``,",
            "   and build the documentation again.",
            "",
        ])
    out: list[str] = []
    without: list[str] = []
    unreadable: list[str] = []
    for path in files:
        rel = path.relative_to(root) if path.is_relative_to(root) else path
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError):
            unreadable.append(str(rel))
            continue
        rows = records_of(data)
        if not rows:
            without.append(str(rel))
            continue
        title = f"``{rel}``"
        if isinstance(data, dict) and isinstance(data.get("robot"), str):
            title = f"{data['robot']} (``{rel}``)"
        out += [title, "~" * len(title), ""]
        for key in ("generated", "created", "date", "version", "toolkit_version"):
            if isinstance(data, dict) and key in data:
                out += [f"{key}: {_cell(_fmt(data[key]))}", ""]
                break
        out += _table(rows)
    if without:
        out += ["Reports without comparison records: " + ", ".join(f"``{w}``" for w in without) + ".", ""]
    if unreadable:
        out += ["Reports that are not valid JSON: " + ", ".join(f"``{u}``" for u in unreadable) + ".", ""]
    if not out:
        out = ["No report under ``reports/`` carries comparison records yet.", ""]
    return "\n".join(out)


def write(reports: Path, out: Path) -> Path:
    """Write :func:`render`'s fragment to ``out`` (only if it changed, to keep builds incremental)."""
    text = render(Path(reports))
    out.parent.mkdir(parents=True, exist_ok=True)
    if not out.exists() or out.read_text() != text:
        out.write_text(text)
    return out


if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    reports_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else here.parent / "reports"
    target = Path(sys.argv[2]) if len(sys.argv) > 2 else here / "_generated" / "reproduction_table.inc"
    print(write(reports_dir, target))
