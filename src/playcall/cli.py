"""The `playcall` command (placeholder until the CLI lands)."""

import click


@click.group()
def main() -> None:
    """playcall: from Playbooks to correct-by-construction vehicle controllers."""
