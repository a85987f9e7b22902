"""``dronetune vehicles``: the vehicle presets (or given vehicle files) with their key figures."""
from __future__ import annotations

import json


def add_arguments(parser) -> None:
    parser.add_argument('files', nargs='*', metavar='FILE', help='vehicle files to check and list (default: the presets)')
    parser.add_argument('--json', action='store_true', help='print one JSON object')


def run(args) -> int:
    from ..vehicles import load_vehicle, presets
    rows = [load_vehicle(name).figures() for name in (args.files or presets())]   # a bad file stops here
    if args.json:
        print(json.dumps({'vehicles': rows}))
        return 0
    print(f'{"vehicle":<12} {"mass kg":>8} {"Ixx Iyy Izz kg m^2":>30} {"arm m":>7} {"layout":>9} {"hover rad/s":>11} '
          f'{"of max":>6} {"T/W":>5} {"tau up/down s":>14}')
    for r in rows:
        inertia = ' '.join(f'{v:.3g}' for v in r['inertia'])
        print(f'{r["name"]:<12} {r["mass"]:>8.4g} {inertia:>30} {r["arm_length"]:>7.3f} {r["layout"]:>9} '
              f'{max(r["hover_rotor_speed"]):>11.1f} {r["hover_share_of_max_speed"]:>6.0%} {r["thrust_to_weight"]:>5.2f} '
              f'{"/".join(f"{t:g}" for t in r["motor_time_constants"]):>14}')
    print('sources: the comments of each file (dronetune_ros/vehicles/presets/<name>.yaml); docs/vehicles.md')
    return 0
