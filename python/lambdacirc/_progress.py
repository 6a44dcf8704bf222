"""Progress bars (tqdm) for the command line and the long library calls of
:mod:`lambdacirc.figures` and :mod:`lambdacirc.phase_map`.

A bar goes to stderr, shows the elapsed time and an estimate of the remaining one, and is one
character narrower than the terminal, so it never wraps; the item being worked on is shown
last, where the terminal's width cuts it first. When stderr is not a terminal (a log file,
a pipe, a batch job) the command line reports in plain lines instead, one at each tenth of
the work and no more often than every :data:`LINE_INTERVAL` seconds, so a short run prints
none and a long one a handful. Both are silent with ``--quiet``.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time

__all__ = ["abandon", "bar", "stepping"]

# The terminal's size when it does not say (a file object without a descriptor, a size of 0):
# tqdm would take 0 rows as "no room" and print nothing.
DEFAULT_SIZE = (80, 24)
# elapsed<remaining, without the rate: the ETA is what a long run needs, and the line stays
# short enough for a case name at 80 columns
BAR_FORMAT = "{desc}: {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} [{elapsed}<{remaining}]{postfix}"
# The fewest seconds between two progress lines off a terminal (and before the first).
LINE_INTERVAL = 2.0
# The clock of the progress lines (a test replaces it).
_clock = time.monotonic


def _size(stream):
    """(columns, lines) of the terminal behind ``stream``, each :data:`DEFAULT_SIZE`'s when
    unknown."""
    try:
        cols, lines = os.get_terminal_size(stream.fileno())
    except (AttributeError, OSError, ValueError):  # io.UnsupportedOperation is both
        cols, lines = 0, 0
    return (cols if cols > 0 else DEFAULT_SIZE[0], lines if lines > 0 else DEFAULT_SIZE[1])


class _Off:
    """The bar that shows nothing (quiet, not a terminal, no progress asked for): tqdm's
    methods that the package calls, doing nothing, so that tqdm is imported only for a bar
    that is shown (its import is a good part of the command's start-up)."""

    leave = False

    def update(self, n=1):
        """Nothing (a bar would advance by ``n``)."""

    def set_postfix_str(self, s="", refresh=True):
        """Nothing (a bar would show ``s`` after its counts)."""

    def close(self):
        """Nothing (a bar would end its line)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class _Lines(_Off):
    """Progress off a terminal: a line "desc: 40% (400/1000) 12 s elapsed, about 18 s left,
    item" when the work passes a tenth of ``total`` and :data:`LINE_INTERVAL` seconds have
    passed since the start or the last line; nothing else (no carriage returns)."""

    def __init__(self, total, desc, stream):
        self.total, self.desc, self.stream = int(total), desc, stream
        self.n, self.item = 0, ""
        self.start = self.last = _clock()
        self.tenth = 0  # the last tenth reported

    def update(self, n=1):
        self.n += n
        tenth = min(10, self.n * 10 // self.total)
        now = _clock()
        if tenth > self.tenth and now - self.last >= LINE_INTERVAL:
            self.tenth, self.last = tenth, now
            elapsed = now - self.start
            left = elapsed * (self.total - self.n) / self.n if self.n else 0.0
            line = (f"{self.desc}: {100 * self.n // self.total}% ({self.n}/{self.total}) "
                    f"{elapsed:.0f} s elapsed, about {left:.0f} s left"
                    + (f", {self.item}" if self.item else ""))
            try:
                self.stream.write(line + "\n")
                self.stream.flush()
            except (OSError, ValueError):
                pass

    def set_postfix_str(self, s="", refresh=True):
        self.item = s


def bar(total, desc, quiet=False, file=None):
    """A tqdm bar of ``total`` steps labelled ``desc`` on ``file`` (default stderr) when it is
    a terminal, plain progress lines (:class:`_Lines`) when it is not; nothing when ``quiet``
    or when ``total`` is not positive. Use it as a context manager; ``set_postfix_str(item)``
    names the step under way."""
    stream = sys.stderr if file is None else file
    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):
        tty = False
    if quiet or not total > 0:
        return _Off()
    if not tty:
        return _Lines(total, desc, stream)
    from tqdm import tqdm

    cols, lines = _size(stream)
    return tqdm(total=int(total), desc=desc, file=stream, ncols=cols - 1, nrows=lines,
                bar_format=BAR_FORMAT, leave=True)


@contextlib.contextmanager
def stepping(progress, total, desc):
    """The bar a library function advances, from its ``progress`` argument: None or False, no
    bar; True, a new bar of ``total`` steps (``tqdm.auto``: a widget in a notebook), closed on
    exit; otherwise a bar the caller made (anything with ``update(n)`` and
    ``set_postfix_str(s)``, such as a tqdm bar), left open for the caller's later steps."""
    if progress is None or progress is False:
        yield _Off()
    elif progress is True:
        from tqdm.auto import tqdm as auto

        with auto(total=total, desc=desc, bar_format=BAR_FORMAT) as b:
            yield b
    else:
        yield progress


def abandon(progress_bar):
    """Clear ``progress_bar``'s line and close it, so that an error message printed next
    starts on a clean line (closing it as usual would redraw the bar after the message)."""
    progress_bar.leave = False
    progress_bar.close()
