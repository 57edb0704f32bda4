"""``python -m trical``: the same as the ``trical`` command."""

from .cli import main

if __name__ == "__main__":
    main()
