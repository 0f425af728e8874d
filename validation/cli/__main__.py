"""``python -m validation.cli``: the ``pasoro`` console script."""

from validation.cli import main

main()
