"""The `flipflow` command and its subcommands.

`entry` is the console script's name, `flipflow.app.cli:entry`, kept from before the CLI became a
package so that an environment installed earlier keeps its `flipflow` command; it loads the commands
only when run.
"""


def entry() -> None:
    """Run the `flipflow` command (`commands.entry`)."""
    from .commands import entry as run_command

    run_command()
