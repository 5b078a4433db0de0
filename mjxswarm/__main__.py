"""``python -m mjxswarm ...``: the same command line as the ``mjxswarm`` script."""

import sys

from mjxswarm.cli import main

if __name__ == '__main__':
  sys.exit(main())
