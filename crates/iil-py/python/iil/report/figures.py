"""The report's figures (matplotlib's object API on the Agg canvas: no pyplot state, no
display needed). Each function draws one figure from the runs and saves it as PNG."""

from __future__ import annotations

import math
import pathlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, NullFormatter

import iil.log
from iil.report import curves, initial_states
from iil.report.baselines import BaselineRun
from iil.report.groups import Group
from iil.report.runs import Run

FloatArray = npt.NDArray[np.float64]
DPI = 110


def learning_curves(groups: Sequence[Group], path: pathlib.Path, window: int) -> None:
    """Evaluation mean after each training episode: raw (each run thin, mean ± std shaded)
    and smoothed over `window` episodes, one row per env."""
    _curves(groups, path, window, lambda r: r.eval_means,
            "evaluation mean return", "Learning curves")


def feedback_rates(groups: Sequence[Group], path: pathlib.Path, window: int) -> None:
    """Each training episode's feedback rate, laid out as the learning curves."""
    _curves(groups, path, window, lambda r: r.feedback_rates,
            "feedback rate (steps with feedback / steps)", "Feedback rate")


def training_returns(groups: Sequence[Group], path: pathlib.Path, window: int) -> None:
    """Each training episode's return — of the agent under correction, or of the teacher in
    control (direct control, scenario 5) — laid out as the learning curves."""
    _curves(groups, path, window, lambda r: r.train_returns,
            "training episode return", "Training episodes' returns")


def test_returns(groups: Sequence[Group], path: pathlib.Path) -> None:
    """Histograms of the test phase's returns, one panel per group, stacked by seed."""
    shown = [g for g in groups if any(r.test_returns.size for r in g.runs)]
    fig, axes = _grid(len(shown), 5.0, 3.2)
    for ax, group in zip(axes, shown):
        runs = [r for r in group.runs if r.test_returns.size]
        ax.hist([r.test_returns for r in runs], bins=30, stacked=True,
                label=[f"seed {r.seed}" for r in runs])
        pooled = np.concatenate([r.test_returns for r in runs])
        ax.set_title(f"{group.label}\n{pooled.size} episodes, mean {pooled.mean():.1f}",
                     fontsize=8)
        ax.set_xlabel("test return")
        ax.set_ylabel("episodes")
        ax.legend(fontsize=6)
    _save(fig, path, "Test-phase returns")


def initial_state_returns(groups: Sequence[Group], path: pathlib.Path) -> None:
    """Test returns per start condition (intervals ±w, widest first, then fixed states), one
    panel per env/algorithm/teacher/preset; the median is written above each box."""
    series: dict[str, list[Run]] = {}
    for group in groups:
        series.setdefault(group.series, []).extend(group.runs)
    panels = [(label, initial_states.by_condition(runs)) for label, runs in series.items()]
    panels = [(label, pooled) for label, pooled in panels if pooled]
    widest = max((len(p) for _, p in panels), default=1)
    # Panels of many conditions (scenario 2: 16) one per row, a box every 0.9 inch.
    fig, axes = _grid(len(panels), max(4.0, 0.9 * widest), 3.4, columns=1 if widest > 4 else 2)
    for ax, (label, pooled) in zip(axes, panels):
        _boxes(ax, [p.returns for p in pooled], [p.condition.label for p in pooled])
        for i, p in enumerate(pooled, start=1):
            ax.annotate(f"{np.median(p.returns):.1f}\n({p.returns.size})", (i, 1.0),
                        xycoords=("data", "axes fraction"), ha="center", va="bottom",
                        fontsize=7)
        ax.set_title(label, fontsize=8, pad=24)
        ax.set_xlabel("initial states of the test episodes")
        ax.set_ylabel("test return")
        ax.tick_params(axis="x", labelsize=7, rotation=20)
    _save(fig, path, "Test returns by initial-state interval")


#: Frames shown of each episode of a strip, evenly spaced from its first to its last.
STRIP_FRAMES = 6
#: The frames' height in a strip, in pixels (the width keeps the env's frame's proportions):
#: small enough for a page of strips.
STRIP_HEIGHT = 160


def strip_episodes(run: Run) -> list[tuple[str, str, int]]:
    """The episodes a run's strip shows, as (title, phase, episode index): its first, its
    solved-at (when it was solved elsewhere than there) and its last training episode, and its
    first test episode."""
    last = run.train_lengths.size - 1
    chosen = [("first training episode", "train", 0)]
    if run.solved_at is not None and 0 < run.solved_at - 1 < last:
        chosen.append((f"solved at episode {run.solved_at}", "train", run.solved_at - 1))
    if last > 0:
        chosen.append((f"last training episode ({last + 1})", "train", last))
    if run.test_returns.size:
        chosen.append(("first test episode", "test", 0))
    return chosen


def episode_strip(group: Group, path: pathlib.Path) -> bool:
    """A strip of frames of the group's first run, replayed from its log (`iil.log.frames`):
    a row per episode of `strip_episodes`, `STRIP_FRAMES` frames each, with the actions drawn.
    Returns False (no figure) for a log the env does not reproduce exactly."""
    run = group.runs[0]
    env = iil.make(str(run.config.get("env")), run.config.get("env_options") or None)
    width, height = env.frame_size
    size = (round(STRIP_HEIGHT * width / height), STRIP_HEIGHT)
    try:
        rows = [(title, iil.log.frames(run.path, episode=i, phase=phase, size=size))
                for title, phase, i in strip_episodes(run)]
    except iil.log.NotReplayableError:
        return False
    aspect = width / height
    fig = Figure(figsize=(1.5 * aspect * STRIP_FRAMES, 1.5 * len(rows) + 0.5),
                 layout="constrained")
    axes = np.asarray(fig.subplots(len(rows), STRIP_FRAMES, squeeze=False))
    for row, (title, frames) in zip(axes, rows):
        picks = np.linspace(0, len(frames) - 1, STRIP_FRAMES).round().astype(int)
        for ax, t in zip(row, picks):
            ax.imshow(frames[t])
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_xlabel(f"step {t}", fontsize=7)
        row[0].set_ylabel(title, fontsize=7)
    _save(fig, path, f"{group.label}, seed {run.seed}")
    return True


def _boxes(ax: Axes, samples: Sequence[FloatArray], labels: Sequence[str]) -> None:
    """A box per sample; a sample whose values are all equal (every test episode solved to
    the step limit) is a dot with its value, not a box of no height."""
    spread = [i for i, v in enumerate(samples) if np.ptp(v) > 0]
    if spread:
        ax.boxplot([samples[i] for i in spread], positions=[i + 1 for i in spread])
    for i, v in enumerate(samples):
        if np.ptp(v) == 0:
            ax.plot(i + 1, v[0], "D", color="k", ms=5)
            ax.annotate(f"all {v[0]:g}", (i + 1, v[0]), xytext=(0, -11),
                        textcoords="offset points", ha="center", fontsize=7)
    ax.set_xticks(range(1, len(samples) + 1), labels)
    ax.set_xlim(0.5, len(samples) + 0.5)


def initial_state_scatter(group: Group, path: pathlib.Path) -> None:
    """Each test episode's return against each component of its initial state, and against
    its largest |component| (log scale), coloured by return."""
    runs = [r for r in group.runs if r.test_starts.size]
    starts = np.concatenate([r.test_starts for r in runs])
    returns = np.concatenate([r.test_returns for r in runs])
    components = starts.shape[1]
    fig, axes = _grid(components + 1, 3.0, 2.6, columns=min(components + 1, 5))
    for i, ax in enumerate(axes[:components]):
        ax.scatter(starts[:, i], returns, c=returns, s=4, cmap="viridis")
        ax.set_xlabel(f"initial state[{i}]")
        ax.set_ylabel("test return")
    ax = axes[components]
    norm = np.max(np.abs(starts), axis=1)
    ax.scatter(np.where(norm > 0, norm, np.nan), returns, c=returns, s=4, cmap="viridis")
    if np.any(norm > 0):
        ax.set_xscale("log")
        ax.xaxis.set_minor_formatter(NullFormatter())  # they overlap on a short decade
    ax.set_xlabel("max |initial state component|")
    ax.set_ylabel("test return")
    _save(fig, path, f"Test return vs initial state: {group.label}")


def against_env_steps(groups: Sequence[Group], baselines: Sequence[BaselineRun],
                      path: pathlib.Path) -> None:
    """Evaluation mean against the env steps spent (log scale), one panel per env with RL
    baselines: each RL seed and each taught run a line (taught runs count their pre-training
    stage), the env's threshold dashed, a dot where a run first reached it."""
    envs = sorted({b.env for b in baselines})
    fig, axes = _grid(len(envs), 6.0, 4.0)
    for ax, env in zip(axes, envs):
        lines: list[tuple[str, str, list[tuple[npt.NDArray[np.int64], FloatArray]]]] = []
        for algo in sorted({b.algo for b in baselines if b.env == env}):
            runs = [b for b in baselines if b.env == env and b.algo == algo]
            lines.append((algo, f"{runs[0].label}, {len(runs)} seeds",
                          [(b.env_steps, b.means) for b in runs]))
        for group in (g for g in groups if g.env == env):
            lines.append((group.algorithm, f"{group.label}, {len(group.runs)} seeds",
                          [_taught(r) for r in group.runs]))
        threshold = next(b.threshold for b in baselines if b.env == env)
        for (color, style), (_, label, series) in zip(_styles([a for a, _, _ in lines]), lines):
            for i, (steps, means) in enumerate(series):
                ax.plot(steps, means, color=color, ls=style, lw=1.0, alpha=0.8,
                        label=label if i == 0 else None)
                hit = np.flatnonzero(means >= threshold)
                if hit.size:
                    ax.plot(steps[hit[0]], means[hit[0]], "o", color=color, ms=4)
        ax.axhline(threshold, color="k", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_title(f"{env} (threshold {threshold:g})", fontsize=9)
        ax.set_xlabel("training env steps (taught runs: with pre-training)")
        ax.set_ylabel("evaluation mean return")
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(0.0, -0.16))
    fig.suptitle("Evaluation mean against training env steps: RL and taught runs")
    fig.savefig(path, dpi=DPI, bbox_inches="tight")


def _taught(run: Run) -> tuple[npt.NDArray[np.int64], FloatArray]:
    """A taught run's evaluations against env steps (a cut last episode has none)."""
    n = min(run.eval_means.size, run.train_lengths.size)
    return run.env_steps[:n], run.eval_means[:n]


def _curves(groups: Sequence[Group], path: pathlib.Path, window: int,
            values: Callable[[Run], FloatArray], ylabel: str, title: str) -> None:
    envs = sorted({g.env for g in groups})
    fig = Figure(figsize=(12.0, 3.8 * len(envs)), layout="constrained")
    # One subfigure per env: its legend goes below its two panels (group labels are long),
    # in the layout, without widening either column.
    subs: npt.NDArray[Any] = np.asarray(fig.subfigures(len(envs), 1, squeeze=False))
    for sub, env in zip(subs.ravel(), envs):
        row = sub.subplots(1, 2)
        shown = [g for g in groups if g.env == env]
        for (color, style), group in zip(_styles([g.algorithm for g in shown]), shown):
            series = [values(r) for r in group.runs]
            for s in series:
                row[0].plot(np.arange(1, len(s) + 1), s, color=color, ls=style, alpha=0.3,
                            lw=0.8)
            runs = f"{len(series)} run" + ("s" if len(series) > 1 else "")
            _band(row[0], curves.band(series), color, style, f"{group.label} ({runs})")
            _band(row[1], curves.band(series, window), color, style, group.label)
        row[0].set_title(f"{env}: raw (thin: each run; band: mean ± std)", fontsize=9)
        row[1].set_title(f"{env}: smoothed over {window} episodes (mean ± std)", fontsize=9)
        for ax in row:
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax.set_xlabel("training episode")
            ax.set_ylabel(ylabel)
        handles, labels = row[0].get_legend_handles_labels()
        # Two columns unless a label is too long for half the figure's width.
        columns = 1 if max((len(label) for label in labels), default=0) > 110 else 2
        sub.legend(handles, labels, loc="outside lower center", ncol=columns, fontsize=7)
    fig.suptitle(title)
    fig.savefig(path, dpi=DPI, bbox_inches="tight")


def _band(ax: Axes, b: curves.Band, color: str, style: str, label: str) -> None:
    """The mean and the shaded mean ± std, the shade clipped to the values the runs reached
    (a return of 200 ± 20 on CartPole is no more than 200)."""
    ax.plot(b.episode, b.mean, color=color, ls=style, lw=1.8, label=label)
    ax.fill_between(b.episode, b.low, b.high, color=color, alpha=0.2)


#: One colour per algorithm in every figure (RL baselines by their algorithm's name too);
#: groups of one algorithm in a panel differ by line style.
ALGORITHM_COLORS = {"d-coach": "C0", "tips": "C1", "hg-dagger": "C2", "bc": "C3",
                    "sac": "C4", "ppo": "C5", "dqn": "C6", "td3": "C8"}
LINE_STYLES = ("-", "--", ":", "-.")


def color_of(algorithm: str) -> str:
    """The algorithm's colour (grey for one the table does not know)."""
    return ALGORITHM_COLORS.get(algorithm.lower(), "C7")


def _styles(algorithms: Sequence[str]) -> list[tuple[str, str]]:
    """(colour, line style) of each of a panel's lines: its algorithm's colour, the styles in
    turn among the lines of one algorithm."""
    seen: dict[str, int] = {}
    styles = []
    for algorithm in algorithms:
        n = seen.get(algorithm, 0)
        seen[algorithm] = n + 1
        styles.append((color_of(algorithm), LINE_STYLES[n % len(LINE_STYLES)]))
    return styles


def _grid(n: int, width: float, height: float, columns: int = 2) -> tuple[Figure, list[Axes]]:
    """A figure of `n` panels (at least one), `columns` per row."""
    n = max(n, 1)
    cols = min(columns, n)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(width * cols, height * rows + 0.6), layout="constrained")
    axes = list(np.asarray(fig.subplots(rows, cols, squeeze=False)).ravel())
    for ax in axes[n:]:
        ax.set_visible(False)
    return fig, axes[:n]


def _save(fig: Figure, path: pathlib.Path, title: str) -> None:
    fig.suptitle(title)
    fig.savefig(path, dpi=DPI)
