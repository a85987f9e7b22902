"""The ``dronetune`` subcommands, one thin module each (``add_arguments(parser)``, ``run(args) -> int``),
wiring the core, the nodes and the reports; ``cli.py`` lists them."""


def add_vehicle_argument(parser, flies: str = 'fly') -> None:
    """``--vehicle NAME|FILE``, the same on every command that flies a vehicle."""
    parser.add_argument('--vehicle', default=None, metavar='NAME|FILE',
                        help=f'{flies} this vehicle (a preset of dronetune vehicles, or a vehicle file); a physical key '
                             'the parameter files give wins, as beside a vehicle key')
