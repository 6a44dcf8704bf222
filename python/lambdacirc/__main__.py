"""``python -m lambdacirc`` — the same as the ``lambdacirc`` console script."""

import sys

try:
    from .cli import main
except KeyboardInterrupt:  # Ctrl-C while the modules load: exit 130 as cli.main does
    sys.exit(130)

if __name__ == "__main__":
    sys.exit(main())
