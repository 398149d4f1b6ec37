"""``python -m sbrl``: run (or sweep) one experiment. See :mod:`sbrl.app`."""

from sbrl.app import main

if __name__ == "__main__":
    main()
