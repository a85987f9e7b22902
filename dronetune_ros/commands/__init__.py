"""The ``dronetune`` subcommands, one thin module each (``add_arguments(parser)``, ``run(args) -> int``),
wiring the core, the nodes and the reports; ``cli.py`` lists them."""
