"""Sweeps: many runs from one file, on Ray (a local one by default, or a cluster).

    pip install "./crates/iil-py[sweep]"
    python -m iil.sweep data/sweeps/scenario8_errors_delays.toml [--address HOST:PORT] [--out DIR]

A sweep file (``iil.sweep.spec``) is a base run config and blocks of axes: grids and random
draws over config keys, configs, presets and seeds. Every point is one taught run (or one RL
baseline run) in a Ray task (``iil.sweep.engine``); its log and summary land in the output
directory, which ``python -m iil.report DIR`` reads as it reads any runs, and the sweep's
table (``iil.sweep.table``) groups the runs by the axes with medians and ranges over seeds.
``docs/sweeps.md`` tells how to run one on a cluster and what a large one costs.
"""

from iil.sweep.engine import Outcome, run
from iil.sweep.spec import Point, Sweep, SweepError, load

__all__ = ["Outcome", "Point", "Sweep", "SweepError", "load", "run"]
