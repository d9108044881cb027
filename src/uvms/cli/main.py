"""The ``uvms`` command: subcommands load lazily, library errors become one-line messages."""

from __future__ import annotations

import importlib
import sys
from typing import Any

import click

from uvms.errors import UvmsError

#: Subcommand name -> "module:attribute" of its click command (imported on first use).
COMMANDS: dict[str, str] = {
    "model": "uvms.cli.model_cmd:model",
    "run": "uvms.cli.run_cmd:run",
    "compare": "uvms.cli.compare_cmd:compare",
    "campaign": "uvms.cli.campaign_cmd:campaign",
}


class LazyGroup(click.Group):
    """A click group whose subcommands are imported only when they run or are listed."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(COMMANDS)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        target = COMMANDS.get(cmd_name)
        if target is None:
            return None
        module_name, attr = target.split(":")
        command: click.Command = getattr(importlib.import_module(module_name), attr)
        return command


@click.group(cls=LazyGroup)
@click.version_option(package_name="uvms")
def cli() -> None:
    """uvms: robust task-priority kinematic control of underwater vehicle-manipulator systems."""


def fail(message: str) -> None:
    """Print a one-line error and exit with status 2."""
    first_line = " ".join(str(message).split())
    click.echo(f"uvms: error: {first_line}", err=True)
    sys.exit(2)


def main(argv: list[str] | None = None) -> Any:
    """Entry point: run the CLI; a library error exits with status 2 and one line, no traceback."""
    try:
        return cli.main(args=argv, prog_name="uvms", standalone_mode=False)
    except click.exceptions.Exit as exc:
        sys.exit(exc.exit_code)
    except click.ClickException as exc:
        exc.show()
        sys.exit(2)
    except click.exceptions.Abort:
        click.echo("uvms: interrupted", err=True)
        sys.exit(130)
    except KeyboardInterrupt:
        click.echo("uvms: interrupted", err=True)
        sys.exit(130)
    except UvmsError as exc:
        fail(str(exc))
    except OSError as exc:
        fail(f"{exc.filename or ''}: {exc.strerror or exc}")


if __name__ == "__main__":
    main()
