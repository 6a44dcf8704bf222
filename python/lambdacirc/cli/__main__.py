"""``python -m lambdacirc.cli``: the same as the ``lambdacirc`` console script."""

import sys

from . import main

if __name__ == "__main__":
    sys.exit(main())
