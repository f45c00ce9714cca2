"""``python -m playcall.cli``: the ``playcall`` command."""

from playcall.cli import main

main()
