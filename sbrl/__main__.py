"""``python -m sbrl``: run (or sweep) one experiment. See :mod:`sbrl.app`.

The harness runs from a checkout (its ``conf/`` and ``experiments/``; see :mod:`sbrl`): an
installed sbrl prints one line saying so and exits with status 2
(:func:`sbrl.require_checkout`)."""

from sbrl.app import main

if __name__ == "__main__":
    main()
