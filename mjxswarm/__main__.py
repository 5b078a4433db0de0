"""``python -m mjxswarm ...``: the same command line as the ``mjxswarm`` script."""

from mjxswarm.cli import main

if __name__ == '__main__':
  main()
