"""Write BENCHMARKS.md from the committed result data in ``benchmarks/data/``.

Every table of BENCHMARKS.md comes from one JSON file in ``benchmarks/data/`` (the measured
medians, timings and counts, with the command, machine, load and date they came from); every
derived figure of the page (which library has the lowest median, how many seeds BO beat random
search, medians over seeds) is computed here from those files. To add a measurement, add or
edit a data file and run the script; never edit BENCHMARKS.md by hand.

Usage::

    python benchmarks/report.py            # rewrite BENCHMARKS.md
    python benchmarks/report.py --check    # exit 1 (with a diff) if BENCHMARKS.md is stale
    python benchmarks/report.py --stdout   # print the page instead of writing it

Data files (``benchmarks/data/NAME.json``): an object with ``title``, ``rows`` (a list of
objects, one per table row) and provenance (``commands``, ``machine``, ``load``,
``recorded`` date, ``commit``; per row where rows were measured at different times).
"""

from __future__ import annotations

import argparse
import difflib
import json
import statistics
import sys
import textwrap
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "benchmarks" / "data"
OUT = ROOT / "BENCHMARKS.md"

#: The problems of the peers protocol in the order of the tables.
NOISE_FREE = ("branin", "goldstein_price", "six_hump_camel", "hartmann3", "hartmann6", "rastrigin4")
NOISY = tuple(f"{p}_noisy" for p in NOISE_FREE)
PROBLEMS = (*NOISE_FREE, *NOISY, "lqr")
#: gaitbo's settings a user chooses between (the rest of the gaitbo rows are design evidence).
GAITBO_SETTINGS = ("gaitbo", "gaitbo-det", "gaitbo-lownoise", "gaitbo-lqr")
PEERS = ("egobox", "skopt", "bayes_opt")
#: Rows measured with earlier defaults; shown in section 5 and used by the design notes.
VARIANTS = ("gaitbo-wide", "gaitbo-log-tail", "gaitbo-log-log-tail")


def load(name: str) -> dict[str, Any]:
    """The data file ``benchmarks/data/<name>.json``."""
    with open(DATA / f"{name}.json", encoding="utf-8") as f:
        return json.load(f)


# ----------------------------------------------------------------------------- formatting
def g3(v: float) -> str:
    """Three significant digits, as the benchmark scripts print them."""
    return f"{v:.3g}"


def ms(v: float) -> str:
    """A time given in ms: one decimal below 1 s, else seconds with two decimals."""
    return f"{v / 1000:.2f} s" if v >= 1000 else f"{v:.1f} ms"


#: Width of the wrapped prose (the tables are not wrapped).
WIDTH = 95


def para(*parts: str) -> list[str]:
    """The parts joined into one paragraph, wrapped, followed by a blank line."""
    text = " ".join(p.strip() for p in parts if p and p.strip())
    return [*textwrap.wrap(text, WIDTH, break_long_words=False, break_on_hyphens=False), ""]


def bullets(items: list[str]) -> list[str]:
    """A wrapped Markdown list, followed by a blank line."""
    out = []
    for it in items:
        out += textwrap.wrap(
            it,
            WIDTH,
            initial_indent="- ",
            subsequent_indent="  ",
            break_long_words=False,
            break_on_hyphens=False,
        )
    return [*out, ""]


def reg(v: float) -> str:
    """A regret or speed for a table: three decimals from 0.1 on, else three digits."""
    return f"{v:.3f}" if abs(v) >= 0.1 else g3(v)


def sentence(s: str) -> str:
    """``s`` with its first letter capitalised and a final full stop."""
    s = s.strip()
    s = s[:1].upper() + s[1:]
    return s if s.endswith(".") else s + "."


def cell(v: Any) -> str:
    """A table cell: None as a dash, numbers as given."""
    if v is None:
        return "—"
    return str(v)


def table(header: list[str], rows: list[list[Any]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return out


def commands(cmds: list[str]) -> list[str]:
    """A fenced block of shell commands."""
    return ["```sh", *cmds, "```", ""] if cmds else []


def provenance(d: dict[str, Any], **extra: str) -> str:
    """One line: machine, load, build, date and commit of a data file."""
    parts = [f"Machine: {d['machine']}"]
    if d.get("load"):
        parts.append(f"load average {d['load']}")
    if d.get("build"):
        parts.append(d["build"])
    parts += [f"{k} {v}" for k, v in extra.items()]
    when = f"recorded {d['recorded']}" if d.get("recorded") else ""
    if d.get("commit"):
        when += f" (commit {d['commit']})"
    if when:
        parts.append(when)
    return "; ".join(parts) + "."


def source(name: str) -> str:
    return f"Data: [`benchmarks/data/{name}.json`](benchmarks/data/{name}.json)."


# ----------------------------------------------------------------------------- the peers table
class Peers:
    """The peers table indexed by (problem, library)."""

    def __init__(self) -> None:
        self.d = load("peers")
        self.rows = {(r["problem"], r["library"]): r for r in self.d["rows"]}

    def get(self, problem: str, lib: str) -> dict[str, Any] | None:
        return self.rows.get((problem, lib))

    def regret(self, problem: str, lib: str, seeds: bool = False) -> str:
        r = self.get(problem, lib)
        if r is None:
            return "—"
        s = f"{g3(r['median'])} [{g3(r['q25'])}, {g3(r['q75'])}]"
        return s + (f" ({r['seeds']})" if seeds else "")

    def best_peer(self, problem: str) -> dict[str, Any]:
        rows = [self.get(problem, p) for p in PEERS]
        return min((r for r in rows if r is not None), key=lambda r: r["median"])

    def best_gaitbo(self, problem: str) -> dict[str, Any]:
        rows = [self.get(problem, p) for p in GAITBO_SETTINGS]
        return min((r for r in rows if r is not None), key=lambda r: r["median"])


# ----------------------------------------------------------------------------- sections
def header() -> list[str]:
    return [
        "# Benchmarks",
        "",
        "<!-- Generated by benchmarks/report.py from benchmarks/data/*.json: edit the data or the",
        "generator and run `python benchmarks/report.py`; `python benchmarks/report.py --check`",
        "(part of the tests) fails when this page does not match its data. -->",
        "",
        *para(
            "gaitbo's measured numbers, by the questions a user asks. Every table names the",
            "command that measured it, the machine, the load average (`uptime`) during the run",
            "and the date the numbers were recorded, with the commit; its data file is linked",
            "below it. The machine is shared with other jobs, and timings taken under load",
            "spread by 10-30 % between runs: compare timings within one table. Why the defaults",
            "are what they are, and what else was measured on the way, is in the design notes",
            "([docs/design/](docs/design/README.md)).",
        ),
        "1. [How good are the answers?](#1-how-good-are-the-answers)",
        "2. [How fast is one iteration?](#2-how-fast-is-one-iteration)",
        "3. [How does the cost grow with the data?](#3-how-does-the-cost-grow-with-the-data)",
        "4. [Against whom? gaitbo and its peers](#4-against-whom-gaitbo-and-its-peers)",
        "5. [Other settings in the same protocol](#5-other-settings-in-the-same-protocol)",
        "",
    ]


SETTING_HEADERS = [
    "problem",
    "defaults",
    "declared deterministic",
    "declared low noise",
    "`gaitbo lqr`'s settings",
]


def how_good(peers: Peers) -> list[str]:
    d = peers.d
    out = [
        "## 1. How good are the answers?",
        "",
        "### Test functions and the noisy LQR",
        "",
        *para(
            "Median regret [first quartile, third quartile] (number of seeds) of gaitbo's",
            "recommendation after 200 evaluations, by setting: the defaults; the objective",
            "declared deterministic (`min_noise_variance=1e-14`; noise-free problems); the noise",
            'declared small (`noise_prior="low"`; noisy problems and the LQR); the settings of',
            "`gaitbo lqr` (the LQR). Regret is measured on the noise-free function (for the LQR:",
            "the exact expected log cost minus its optimum); the protocol, the commands and the",
            "peers are in section 4. Lower is better; the lowest median of a row is in bold.",
        ),
    ]
    rows = []
    for p in PROBLEMS:
        best = peers.best_gaitbo(p)["median"]
        row = [f"`{p}`"]
        for lib in GAITBO_SETTINGS:
            r = peers.get(p, lib)
            s = peers.regret(p, lib, seeds=True)
            row.append(f"**{s}**" if r is not None and r["median"] == best else s)
        rows.append(row)
    out += table(SETTING_HEADERS, rows)
    out += [""]
    out += para(
        "Noise std of the noisy problems:",
        ", ".join(f"`{k}` {v}" for k, v in d["noise_sigma"].items()) + ".",
        provenance(d),
        source("peers"),
    )
    out += fox_quality()
    return out


def fox_quality() -> list[str]:
    bvr, st = load("fox_bo_vs_random"), load("fox_settings")
    rows, med = bvr["rows"], bvr["medians"]
    for key, value in med.items():  # the recorded medians must agree with the rows
        computed = statistics.median(r[key] for r in rows)
        if abs(computed - value) > 0.0011:
            raise ValueError(f"fox_bo_vs_random: median {key} {value} but rows give {computed}")
    wins = sum(r["bo_recommended"] > r["random"] for r in rows)
    ht = bvr["hand_tuned"]
    beat_ht = sum(r["bo_recommended"] > ht["assessed"] for r in rows)
    no_fall = sum(r["bo_recommended_2min_falls"] == 0 for r in rows)
    out = [
        "### Gait optimization of the simulated biped Fox (`gaitbo fox`)",
        "",
        *para(
            "The paper's experiment ([docs/fox.md](docs/fox.md)): 100 evaluations of eq. 13,",
            "each three 12-s walks.",
            bvr["conditions"],
        ),
        *commands(bvr["commands"]),
    ]
    out += table(
        [
            "seed",
            "BO recommended",
            "2-min walks: speed / falls",
            "BO best observed",
            "2-min walks",
            "random search best",
            "2-min walks",
        ],
        [
            [
                r["seed"],
                f"{r['bo_recommended']:.3f}",
                f"{r['bo_recommended_2min']:.3f} / {r['bo_recommended_2min_falls']}",
                f"{r['bo_best']:.3f}",
                f"{r['bo_best_2min']:.3f} / {r['bo_best_2min_falls']}",
                f"{r['random']:.3f}",
                f"{r['random_2min']:.3f} / {r['random_2min_falls']}",
            ]
            for r in rows
        ]
        + [
            [
                "median",
                f"**{med['bo_recommended']:.3f}**",
                f"{med['bo_recommended_2min']:.3f}",
                f"{med['bo_best']:.3f}",
                "",
                f"**{med['random']:.3f}**",
                f"{med['random_2min']:.3f}",
            ]
        ],
    )
    r2k = bvr["random_2000"]
    out += [""]
    out += para(
        f"Speeds in m/s. BO's recommended gait is faster than random search's best in {wins}",
        f"of {len(rows)} seeds and faster than the hand-tuned gait `HAND_TUNED`",
        f"({ht['assessed']:.3f} m/s, {ht['assessed_falls']} fall in the 20 runs; 2-minute walks",
        f"{ht['two_min']:.3f} m/s, {ht['two_min_falls']} falls) in {beat_ht}; {no_fall} of the",
        f"{len(rows)} recommended gaits walk all five 2-minute walks without a fall. Random",
        f"search with 2,000 evaluations ({r2k['seeds']} seeds; {r2k['note']}):",
        ", ".join(f"{v:.3f}" for v in r2k["assessed"]) + " m/s.",
        f"Wall time: {bvr['wall']}.",
        provenance(bvr),
        source("fox_bo_vs_random"),
    )
    out += para("Over more seeds and with a larger budget.", st["conditions"])
    out += table(
        [
            "setting",
            "evaluations",
            "seeds",
            "recommended gait: median",
            "quartiles",
            "mean",
            "seeds without a walking gait",
            "median best observed",
            "command",
            "recorded",
        ],
        [
            [
                f"`{r['variant']}`",
                r["evals"],
                r["seeds"],
                f"{r['median']:.3f}",
                f"{r['q25']:.3f}-{r['q75']:.3f}",
                f"{r['mean']:.3f}",
                f"{r['never_walked']}/{r['seeds']}",
                f"{r['median_best_observed']:.3f}",
                f"`{r['command']}`",
                f"{r['recorded']} ({r['commit']})",
            ]
            for r in st["rows"]
        ],
    )
    out += [""]
    out += para(
        f"Machine: {st['machine']}.",
        source("fox_settings"),
        "Why four times the budget leaves the median where it is: [docs/fox.md](docs/fox.md),",
        '"Where the fast gaits are".',
    )
    return out


def how_fast(peers: Peers) -> list[str]:
    out = [
        "## 2. How fast is one iteration?",
        "",
        "### Overhead per iteration in the peers protocol",
        "",
        *para(
            "Median wall time per iteration spent in gaitbo (`ask` + `tell` + `recommend`; the",
            "objective excluded), 200 evaluations, by setting (seeds as in section 1).",
            peers.d["overhead_caveat"],
        ),
    ]
    rows = []
    for p in PROBLEMS:
        row = [f"`{p}`"]
        for lib in GAITBO_SETTINGS:
            r = peers.get(p, lib)
            row.append(ms(r["overhead_ms"]) if r else "—")
        rows.append(row)
    out += table(SETTING_HEADERS, rows)
    out += [""]
    out += para(provenance(peers.d), source("peers"))

    m = load("minimize_8d")
    out += ["### A 200-evaluation run on the 8-D LQR", "", *para(sentence(m["conditions"]))]
    out += commands(m["commands"])
    out += table(
        ["seed", "median ask", "mean ask", "max ask", "wall (of which objective)", "regret"],
        [
            [
                r["seed"],
                ms(r["median_ask_ms"]),
                ms(r["mean_ask_ms"]),
                f"{r['max_ask_ms']} ms",
                f"{r['wall_s']} s ({r['objective_s']} s)",
                f"{r['regret']:.3f}",
            ]
            for r in m["rows"]
        ],
    )
    mid = statistics.median(r["median_ask_ms"] for r in m["rows"])
    out += [""]
    out += para(
        f"Median of the three runs' median ask: {ms(mid)}.", provenance(m), source("minimize_8d")
    )

    o = load("bench_optimizer")
    out += [
        "### Components (criterion benches of `bo-core`)",
        "",
        *para("One `ask` of the Rust optimizer.", o["conditions"]),
        *commands(o["commands"]),
    ]
    out += table(
        ["d", "n", "refit, before", "refit", "between refits, before", "between refits"],
        [
            [
                r["d"],
                r["n"],
                r["refit_before"],
                r["refit"],
                r["incremental_before"],
                r["incremental"],
            ]
            for r in o["rows"]
        ],
    )
    out += ["", *para(provenance(o), source("bench_optimizer"))]

    gp = load("bench_gp")
    out += [*para("The Gaussian process.", gp["conditions"]), *commands(gp["commands"])]
    out += table(gp["headers"], [[r[c] for c in gp["columns"]] for r in gp["rows"]])
    out += ["", *para(provenance(gp), source("bench_gp"))]

    inner = load("bench_inner")
    out += para("The inner optimizers and the LQR problem.", inner["note"])
    out += table(
        ["bench", "command", "time", "load", "recorded"],
        [
            [
                r["bench"],
                f"`{r['command']}`",
                r["time"],
                r["load"],
                f"{r['recorded']} ({r['commit']})",
            ]
            for r in inner["rows"]
        ],
    )
    out += ["", *para(f"Machine: {inner['machine']}.", source("bench_inner"))]

    ep = load("fox_episode")
    out += ["### The simulator and the main job", ""]
    out += table(
        ["measurement", "command", "result", "load", "recorded"],
        [
            [
                r["measurement"],
                f"`{r['command']}`",
                r["result"],
                r["load"],
                f"{r['recorded']} ({r['commit']})",
            ]
            for r in ep["rows"]
        ],
    )
    out += ["", *para(f"Machine: {ep['machine']}.", source("fox_episode"))]

    job = load("fox_main_job")
    out += para(f"`gaitbo fox` with its defaults ({job['conditions']}):")
    out += table(
        [
            "command",
            "machine",
            "load",
            "wall",
            "optimization",
            "checks",
            "figures + GIF",
            "recorded",
        ],
        [
            [
                f"`{r['command']}`",
                r["machine"],
                r["load"],
                f"{r['wall_s']} s" + (f" ({r['user_s']} s user)" if r["user_s"] else ""),
                f"{r['optimization_s']} s",
                f"{r['checks_s']} s",
                f"{r['figures_s']} s",
                f"{r['recorded']} ({r['commit']})",
            ]
            for r in job["rows"]
        ],
    )
    out += ["", *para(job["note"], source("fox_main_job"))]
    return out


def cost_growth() -> list[str]:
    s = load("scaling_ask")
    out = [
        "## 3. How does the cost grow with the data?",
        "",
        "### One `ask` against the number of observations n (d = 8)",
        "",
        *para(s["conditions"]),
        *commands(s["commands"]),
    ]
    sl = s["slopes"]
    out += table(
        [
            "n",
            "ask, refit every step",
            "ask, between refits",
            "`refit_growth=0.05`: steps per refit k",
            "amortized per ask",
        ],
        [
            [r["n"], ms(r["refit_ms"]), ms(r["between_ms"]), r["k"], ms(r["amortized_ms"])]
            for r in s["rows"]
        ]
        + [
            [
                "log-log slope, n ≥ 200 (all n)",
                "{} ({})".format(*sl["refit"]),
                "{} ({})".format(*sl["between"]),
                "—",
                "{} ({})".format(*sl["amortized"]),
            ]
        ],
    )
    out += ["", *para(s["repeat"], provenance(s), source("scaling_ask"))]
    out += [f"![time per ask against n]({s['figure']})", ""]
    out += para(
        "A refit costs (number of likelihood evaluations) × (n³/3 for the Cholesky factor + n³",
        "for `K⁻¹` in the gradient), about 20 evaluations when warm-started; the acquisition",
        "search costs 2,000 DIRECT candidates × (O(n d) kernel values + n² for the triangular",
        'solve) plus a few hundred L-BFGS-B evaluations × 2n². So "between refits" tends to',
        'slope 2 and "refit every step" to slope 3; at n ≤ 2,000 both are still below, because',
        "the kernel values and DIRECT's bookkeeping are a large share at small n and warm refits",
        "need fewer iterations as n grows. How the time per step was brought down:",
        "[docs/design/performance.md](docs/design/performance.md).",
    )
    r = load("refit_schedule")
    out += [
        "### Thinning the refits: `refit_growth` (default 0: a refit at every observation)",
        "",
        *para(
            "`refit_growth = g` refits once `n − n_fit ≥ max(refit_every, ⌈g · n_fit⌉)` (with",
            "0.05: every observation up to n = 20, every 5th at n = 100, every 50th at",
            "n = 1,000); between refits an observation extends the Cholesky factor in O(n²).",
            "`warm_refit_max_iter` (default 0: no cap) caps the L-BFGS-B iterations of the warm",
            "refits. What they cost in regret and save in time on the LQR experiment.",
            r["conditions"],
        ),
        *commands(r["commands"]),
    ]
    out += table(
        [
            "settings",
            "`refit_growth`",
            "`warm_refit_max_iter`",
            "runs",
            "mean regret",
            "median regret",
            "wall per run",
        ],
        [
            [
                x["settings"],
                x["refit_growth"],
                x["warm_refit_max_iter"],
                x["runs"],
                reg(x["mean_regret"]),
                reg(x["median_regret"]),
                f"{x['wall_s']} s",
            ]
            for x in r["rows"]
        ],
    )
    out += ["", *para(r["paired"], provenance(r), source("refit_schedule"))]
    t = load("refit_schedule_time")
    out += para(t["title"] + ".", sentence(t["conditions"]))
    out += table(
        ["`refit_growth`, `warm_refit_max_iter`", "median ask", "mean ask"],
        [
            [
                f"{x['refit_growth']}, {x['warm_refit_max_iter']}",
                " / ".join(f"{v}" for v in x["median_ask_ms"]) + " ms",
                " / ".join(f"{v}" for v in x["mean_ask_ms"]) + " ms",
            ]
            for x in t["rows"]
        ],
    )
    out += ["", *para(provenance(t), source("refit_schedule_time"))]
    out += para(
        "The default refits at every observation: the thinned schedules cost regret on the",
        "noisy LQR with the engine's defaults. `refit_growth = 0.05` is the setting for runs of",
        "hundreds to thousands of evaluations, where the O(n³) refits dominate.",
    )
    return out


def against_whom(peers: Peers) -> list[str]:
    d = peers.d
    out = [
        "## 4. Against whom? gaitbo and its peers",
        "",
        *para(
            "Peers: " + ", ".join(f"{k} {v}" for k, v in d["versions"].items()),
            '(the extra `bench`: `pip install ".[bench]"`). The protocol (`benchmarks/peers.py`,',
            "its docstring):",
        ),
        *bullets(d["protocol"]),
        "The libraries and settings:",
        "",
        *bullets([f"`{k}`: {v}." for k, v in d["libraries"].items() if k not in VARIANTS]),
        *commands(d["commands"]),
        *para(d["seeds_note"]),
        "### Who has the lowest median regret",
        "",
        *para(
            "Per problem: gaitbo's defaults, its best setting for the problem (section 1) and",
            "the best peer, by median regret (seeds in parentheses); in bold where lower than",
            "the best peer.",
        ),
    ]
    rows = []
    n_def = n_best = 0
    for p in PROBLEMS:
        bp = peers.best_peer(p)
        de = peers.get(p, "gaitbo")
        bg = peers.best_gaitbo(p)
        def_wins = de["median"] < bp["median"]
        best_wins = bg["median"] < bp["median"]
        n_def += def_wins
        n_best += best_wins
        ds = f"{g3(de['median'])} ({de['seeds']})"
        bs = f"{g3(bg['median'])} ({bg['seeds']}), `{bg['library']}`"
        rows.append(
            [
                f"`{p}`",
                f"**{ds}**" if def_wins else ds,
                f"**{bs}**" if best_wins else bs,
                f"`{bp['library']}` {g3(bp['median'])} ({bp['seeds']})",
            ]
        )
    out += table(["problem", "gaitbo defaults", "gaitbo, best setting", "best peer"], rows)
    out += [""]
    out += para(
        f"With its defaults gaitbo has a lower median than every peer on {n_def} of",
        f"{len(PROBLEMS)} problems; with the setting a user would declare (deterministic, low",
        f"noise, or `gaitbo lqr`'s) on {n_best} of {len(PROBLEMS)}. A gap smaller than the",
        "quartile range at 10 seeds decides little: the same code on another 10 seeds moves a",
        "median by up to 2×",
        "([docs/design/seeds-and-exploration.md](docs/design/seeds-and-exploration.md)).",
    )
    out += bullets(d["findings"])
    o = load("overhead_same_run")
    base = {r["library"]: r["overhead_ms"] for r in o["rows"]}
    out += ["### Overhead, every library in the same run", "", *para(sentence(o["conditions"]))]
    out += commands(o["commands"])
    out += table(
        ["library", "overhead per iteration", "relative to gaitbo's defaults"],
        [
            [f"`{r['library']}`", ms(r["overhead_ms"]), f"{r['overhead_ms'] / base['gaitbo']:.1f}×"]
            for r in o["rows"]
        ],
    )
    out += ["", *para(provenance(o), source("overhead_same_run"))]
    out += ["### The whole table", ""]
    out += para(
        "Median regret [q25, q75] and median overhead per iteration; the date is when the",
        "row's median was recorded.",
        d["overhead_caveat"],
    )
    out += variant_table(peers, (*GAITBO_SETTINGS, *PEERS))
    out += ["", *para(provenance(d), source("peers"))]
    out += [
        "![regret per iteration](docs/img/peers_regret.png)",
        "",
        "![overhead per iteration](docs/img/peers_overhead.png)",
        "",
    ]
    return out


def variant_table(peers: Peers, libs: tuple[str, ...]) -> list[str]:
    rows = []
    for p in PROBLEMS:
        for lib in libs:
            r = peers.get(p, lib)
            if r is None:
                continue
            rows.append(
                [
                    f"`{p}`",
                    f"`{lib}`",
                    r["seeds"],
                    peers.regret(p, lib),
                    ms(r["overhead_ms"]),
                    f"{r['recorded']} ({r['commit']})",
                ]
            )
    return table(["problem", "library", "seeds", "regret", "overhead", "recorded"], rows)


def variants(peers: Peers) -> list[str]:
    d = peers.d
    out = [
        "## 5. Other settings in the same protocol",
        "",
        *para(
            "Rows measured with earlier defaults, kept as the evidence for the current",
            "defaults: the length-scale prior ([docs/design/priors.md](docs/design/priors.md))",
            "and the output transform",
            "([docs/design/output-transform.md](docs/design/output-transform.md)).",
        ),
        *bullets([f"`{k}`: {d['libraries'][k]}." for k in VARIANTS]),
    ]
    out += variant_table(peers, VARIANTS)
    out += ["", *para(provenance(d), source("peers"))]
    return out


def render() -> str:
    """The whole page."""
    peers = Peers()
    lines = [
        *header(),
        *how_good(peers),
        *how_fast(peers),
        *cost_growth(),
        *against_whom(peers),
        *variants(peers),
    ]
    while lines and lines[-1] == "":
        lines.pop()
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true", help="fail if BENCHMARKS.md is stale")
    g.add_argument("--stdout", action="store_true", help="print instead of writing")
    args = ap.parse_args(argv)
    text = render()
    if args.stdout:
        sys.stdout.write(text)
        return 0
    if args.check:
        have = OUT.read_text(encoding="utf-8") if OUT.exists() else ""
        if have == text:
            return 0
        diff = difflib.unified_diff(
            have.splitlines(keepends=True),
            text.splitlines(keepends=True),
            "BENCHMARKS.md (committed)",
            "BENCHMARKS.md (from benchmarks/data)",
        )
        sys.stdout.writelines(diff)
        print(
            "BENCHMARKS.md does not match benchmarks/data: run python benchmarks/report.py",
            file=sys.stderr,
        )
        return 1
    OUT.write_text(text, encoding="utf-8")
    print(f"wrote {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
