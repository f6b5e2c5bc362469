"""The rendered documentation: paper numbers instead of LaTeX labels, no empty table cells, copyable commands.

Two kinds of checks:

* the numbering of ``docs/paper_numbers.py`` on a small LaTeX source whose
  numbers are counted by hand (LaTeX's rules: one number per ``equation``, one
  per line of ``align`` without ``\\nonumber``, separate counters for tables,
  figures and each theorem-like environment), and on the labels whose numbers
  the paper states in its own prose and the toolkit's docs use (Table II is the
  feasibility table, Theorems 1-2, Lemma 1);
* a build of the HTML pages (marked ``slow``) whose visible text must not
  contain raw labels, ``[, ,`` or en dashes inside command lines.
"""

from __future__ import annotations

import html
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS))

import paper_numbers  # noqa: E402

# Hand-counted: eq 1 (equation), align lines 2 and 3 (middle line \nonumber), Table 1,
# Fig. 1, eq 4 inside Theorem 1's body, Remark 1 via a wrapper macro, Theorem 2.
SMALL_TEX = r"""
\newtheorem{theorem}{Theorem}
\newtheorem{remark}{Remark}
\newcommand{\Remark}[2]{\begin{remark}#2 #1\end{remark}}
\begin{document}
\section{Intro}\label{sec:a}
\begin{equation} a = b \label{eq:one} \end{equation}
\begin{align}
 x &= 1 \label{eq:two} \\
 y &= 2 \nonumber \\
 z &= 3 \label{eq:three}
\end{align}
\begin{table} \caption{t} \label{tab:first} \end{table}
\begin{figure} \caption{f} \label{fig:first} \end{figure}
\begin{theorem} \label{thm:one} it holds
\begin{equation} \begin{aligned} u &= v \\ w &= z \end{aligned} \label{eq:four} \end{equation}
\end{theorem}
\Remark{A remark % with a comment \label{eq:ghost}
}{\label{rem:one}}
\begin{theorem} \label{thm:two} \end{theorem}
\end{document}
"""


def test_numbering_of_a_hand_counted_source() -> None:
    numbers = paper_numbers.number_labels(SMALL_TEX)
    got = {label: entry["text"] for label, entry in numbers.items()}
    assert got == {
        "sec:a": "Section 1",
        "eq:one": "eq. (1)",
        "eq:two": "eq. (2)",
        "eq:three": "eq. (3)",
        "tab:first": "Table 1",
        "fig:first": "Fig. 1",
        "thm:one": "Theorem 1",
        "eq:four": "eq. (4)",
        "rem:one": "Remark 1",
        "thm:two": "Theorem 2",
    }


def test_committed_numbers_match_the_papers_own_names() -> None:
    # The paper's prose calls the feasibility table "Table II" (its second table) and numbers the
    # feasibility theorem 1, the stability theorem 2 and the lower bound on T Lemma 1.
    numbers = paper_numbers.load()
    assert numbers["tab:ptcuel_feasible_metrics"]["number"] == "2"
    assert numbers["ptcuel_feasibility_theorem"]["text"] == "Theorem 1"
    assert numbers["ptcuel_stability_theorem"]["text"] == "Theorem 2"
    assert numbers["ptcuel_Lemma"]["text"] == "Lemma 1"
    # every equation label has a number, and the numbers are distinct
    eqs = [e["number"] for k, e in numbers.items() if e["kind"] == "equation"]
    assert "?" not in eqs and len(eqs) == len(set(eqs))


@pytest.mark.skipif(not paper_numbers.DEFAULT_TEX.exists(), reason="the paper's source is not next to the repository")
def test_committed_numbers_are_current() -> None:
    tex = paper_numbers.DEFAULT_TEX.read_text(encoding="utf-8", errors="replace")
    assert paper_numbers.number_labels(tex) == paper_numbers.load()


def test_substitution_keeps_the_keyword_and_the_label_as_tooltip() -> None:
    numbers = {"eq:ptcuel_x": {"kind": "equation", "number": "7", "text": "eq. (7)"},
               "tab:ptcuel_t": {"kind": "table", "number": "2", "text": "Table 2"}}
    assert paper_numbers.substitute("eq. ``ptcuel_x``", numbers) == "eq. :paperref:`(7) <ptcuel_x>`"
    assert paper_numbers.substitute("see tab:ptcuel_t", numbers) == "see :paperref:`Table 2 <tab:ptcuel_t>`"
    assert paper_numbers.substitute(r"\text{(eq. ptcuel_x)}", numbers) == r"\text{(eq. (7))}"
    assert paper_numbers.substitute("ptcuel_unknown", numbers) == "ptcuel_unknown"


def _visible_text(page: Path) -> str:
    text = page.read_text(encoding="utf-8")
    text = re.sub(r"<(script|style)\b.*?</\1>", " ", text, flags=re.DOTALL)
    return html.unescape(re.sub(r"<[^>]+>", " ", text))  # tags and their attributes (tooltips) dropped


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("html")
    env = dict(os.environ, MPLBACKEND="Agg", FEASIBILITY_DOCS_RUN_EXAMPLES="never",
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-E", "-q", "-b", "html", str(DOCS), str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return out


PAGES = ["reproduction.html", "derivations/theorem1.html", "derivations/controller.html"]


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES)
def test_no_raw_labels(built: Path, page: Path) -> None:
    raw = sorted(set(re.findall(r"(?:tab:|eq:|fig:)?ptcuel_\w+", _visible_text(built / page))))
    assert raw == []


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES)
def test_no_empty_list_cells(built: Path, page: Path) -> None:
    assert "[, ," not in _visible_text(built / page)
    assert "[n/a, n/a" not in _visible_text(built / page)


@pytest.mark.slow
def test_commands_have_no_en_dash(built: Path) -> None:
    bad = []
    for page in sorted(built.rglob("*.html")):
        if page.relative_to(built).parts[0] == "_modules":  # highlighted source, not commands
            continue
        text = page.read_text(encoding="utf-8")
        blocks = re.findall(r"<pre>.*?</pre>|<code[^>]*>.*?</code>|<div class=\"code-block-caption\">.*?</div>", text,
                            flags=re.DOTALL)
        bad += [f"{page.relative_to(built)}: {html.unescape(re.sub(r'<[^>]+>', '', b))[:80]!r}"
                for b in blocks if "python" in b and ("\u2013" in html.unescape(b) or "\u2014" in html.unescape(b))]
    assert bad == []


@pytest.mark.slow
def test_index_cites_the_paper_in_full(built: Path) -> None:
    text = " ".join(_visible_text(built / "index.html").split())
    for part in ("Kashyap", "Jagtap", "Keshavan", "arXiv:2503.01866", "2025", "10.48550/arXiv.2503.01866"):
        assert part in text


# -- the exit statuses that the CLI guide (docs/guide/cli.rst) states, run against the commands -------------

def _run(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=env, capture_output=True, text=True, check=False,
                          timeout=timeout)


@pytest.mark.parametrize("args", [
    ("feasibility.bounds", "--robot", "nosuch"),
    ("feasibility.verify", "--robot", "r2", "--T=-1"),
    ("feasibility.verify", "--robot", "nosuch", "--T", "1.7"),
])
def test_bad_input_exits_2_with_one_error_line(args: tuple[str, ...]) -> None:
    # cli.rst, "Output, errors and exit status": one line "error: ..." and exit status 2, no traceback
    proc = _run(*args)
    assert proc.returncode == 2
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in proc.stderr


def test_verify_exits_0_when_every_run_passes_and_1_when_one_fails() -> None:
    # cli.rst, feasibility.verify "Exit status": 0 every run passed, 1 any run failed. The paper's 30 deg
    # ball of R2 at T = 1.7 s passes and the formula's set (the whole position box) fails, as the committed
    # runs of reports/verification/table.md show (220/220 and 4/220).
    common = ("--robot", "r2", "--T", "1.7", "--inside", "0", "--falsify", "0")
    assert _run("feasibility.verify", *common, "--set", "paper", "--samples", "4").returncode == 0
    assert _run("feasibility.verify", *common, "--set", "formula", "--samples", "4").returncode == 1


@pytest.mark.slow
def test_interrupt_exits_130() -> None:
    # cli.rst: "an interrupt exits with 130"
    import signal
    import time

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "feasibility.verify", "--robot", "r2", "--T", "1.7",
                             "--set", "sound", "--samples", "2000"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    # interrupt once the simulations run (their progress line), not while Python is still importing
    seen = []
    for line in proc.stderr:
        seen.append(line)
        if "simulating" in line:
            break
    assert seen and "simulating" in seen[-1], "".join(seen)[-2000:]
    time.sleep(1.0)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err[-2000:]
    assert "Traceback" not in err


def test_substitution_of_a_list_of_labels_shares_the_keyword() -> None:
    numbers = {"eq:ptcuel_a": {"kind": "equation", "number": "17", "text": "eq. (17)"},
               "eq:ptcuel_b": {"kind": "equation", "number": "18", "text": "eq. (18)"}}
    assert paper_numbers.substitute("eqs. ptcuel_a and ptcuel_b", numbers, plain=True) == "eqs. (17) and (18)"
    assert paper_numbers.substitute("eqs. ptcuel_a, ptcuel_b", numbers, plain=True) == "eqs. (17), (18)"
    assert paper_numbers.substitute("ptcuel_a; see ptcuel_b", numbers, plain=True) == "eq. (17); see eq. (18)"
