"""What the benchmarks and studies print, kept as the Markdown they write: lines, tables, the machine's load.

>>> say("# A title"); LINES[-1]
# A title
'# A title'
"""
from __future__ import annotations

import os
from pathlib import Path

#: Every line said so far, in order: the Markdown of the run.
LINES = []


def say(text=""):
    """Print a line (at once: the runs are long) and keep it."""
    print(text, flush=True)
    LINES.append(text)


def table(header, rows):
    """A Markdown table, then an empty line."""
    say("| " + " | ".join(header) + " |")
    say("|" + "---|" * len(header))
    for row in rows:
        say("| " + " | ".join(str(v) for v in row) + " |")
    say()


def load():
    """The machine's load average, as the tables note it."""
    return "load average " + ", ".join(f"{v:.2f}" for v in os.getloadavg()) + f" on {os.cpu_count()} cores"


def write(path):
    """The Markdown said so far, to ``path``."""
    Path(path).write_text("\n".join(LINES) + "\n")
