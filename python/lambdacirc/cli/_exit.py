"""The command line's exit status: the codes, the table each command's help shows, and the
one-line message on stderr."""

from __future__ import annotations

import sys

EXIT_OK = 0
EXIT_DISAGREE = 1  # figures: a spectral prediction disagrees with its simulation
EXIT_USAGE = 2  # argparse's code: a bad argument, decided before any work
EXIT_IO = 3  # an I/O error while writing the results (disk full, permission, ...)
EXIT_MEMORY = 4  # the run needed more memory than it could get (after the size checks passed)
EXIT_INTERRUPTED = 130  # Ctrl-C (SIGINT): 128 + 2, the shell's convention


def exit_codes_epilog(command=None):
    """The "exit status" table of ``command``'s help (of the whole program when None): only
    the codes that command can return (1 is figures' alone; spectrum writes no file)."""
    rows = [(EXIT_OK, "success")]
    if command in (None, "figures"):
        rows.append((EXIT_DISAGREE, ("figures: " if command is None else "")
                     + "a spectral prediction disagrees with the simulation"))
    rows.append((EXIT_USAGE, "usage error: a bad argument, or a run whose arrays would exceed "
                 "the physical memory (or ulimit -v when smaller); decided before any work"))
    rows.append((EXIT_IO, "I/O error while printing the results (e.g. stdout on a full disk)"
                 if command == "spectrum" else
                 "I/O error while writing the results (disk full, permission denied, ...)"))
    rows.append((EXIT_MEMORY, "out of memory during the run"))
    rows.append((EXIT_INTERRUPTED, "interrupted (Ctrl-C)"))
    return "exit status:\n" + "\n".join(f"  {code:<4} {text}" for code, text in rows)


# The whole program's table (``lambdacirc --help``).
EXIT_CODES_EPILOG = exit_codes_epilog()


def say(msg):
    """One line on stderr, prefixed by the program's name; never raises."""
    try:
        sys.stderr.write(f"lambdacirc: {msg}\n")
        sys.stderr.flush()
    except (OSError, ValueError):
        pass
