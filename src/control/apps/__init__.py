"""control.apps: the ``youbot`` command and its subcommands (layer L4, the only argparse).

:mod:`~control.apps.cli` holds the command table; :mod:`~control.apps.parser` the shared
parser, number types and the one user-error path (exit status 2, one line on stderr); every
other module is one subcommand with ``NAME``, ``HELP``, ``add_arguments`` and ``run``.
"""

__all__: list[str] = []
