"""One module per CLI subcommand; see :mod:`setup_assist.cli` for the contract."""
