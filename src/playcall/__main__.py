"""``python -m playcall``: the ``playcall`` command."""

from playcall.cli import main

main()
