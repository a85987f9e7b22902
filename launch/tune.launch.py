"""One tuning: the simulator, controller and optimiser nodes (``ros2 launch dronetune_ros tune.launch.py``).

The simulator and controller run as one ``pair`` process (``pair:=false``: each in its own), as
``dronetune tune`` starts them.

Arguments (``name:=value``; an empty value keeps what the experiment file says):

- ``experiment``: the experiment parameter file (default config/paper.yaml), read after
  config/quadrotor.yaml, which holds the drone under ``/**``;
- ``namespace`` (e.g. ``/w0``): for tunings side by side; the nodes then keep their own clock
  (``<namespace>/clock``, remapped to their ``/clock``) and the run id starts with the namespace;
- ``resume``, ``overwrite`` (true/false), ``output_dir``, ``run_id``, ``seed``, ``record``: the optimiser's run keys;
- ``publish_clock`` (simulator), ``use_sim_time`` (every node);
- ``pair`` (true/false, default true): the simulator and controller in one process;
- ``lockstep_prefix`` (e.g. ``'taskset -c 1'``): command prefix of the simulator and controller, so
  that they share one CPU when apart (see docs/ros.md).

Overrides reach the nodes as ``-p name:=value``, which the nodes apply over every parameter file;
an argument this file does not declare is an error (launch would ignore it). The launch ends when
the optimiser does; if the optimiser fails, or the simulator or controller (or the pair) ends before it, the
launch stops with that reason and exit status 1 (an error raised in an event handler is the one way
launch lets a process's failure become its own exit status).
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, LogInfo, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare

#: Launch argument -> (node it goes to, default, description); '' keeps the experiment file's value.
RUN_ARGUMENTS = {
    'resume': ('optimiser', 'false', "continue the run directory's checkpoint"),
    'overwrite': ('optimiser', 'false', 'replace a run already in the run directory'),
    'output_dir': ('optimiser', '', 'results go to <output_dir>/<run_id>/'),
    'run_id': ('optimiser', '', 'run directory name (default <namespace>_<algorithm>_seed<seed>)'),
    'seed': ('optimiser', '', "seed of the algorithm's random generator"),
    'record': ('optimiser', '', "write each generation's best episode as a rosbag2 bag"),
    'publish_clock': ('simulator', '', 'publish the simulated time on the clock topic'),
}


#: The arguments declared below; anything else given on the command line is refused.
OWN_ARGUMENTS = ('experiment', 'namespace', 'use_sim_time', 'pair', 'lockstep_prefix', *RUN_ARGUMENTS)


def _optimiser_ended(event, context):
    if event.returncode:
        raise RuntimeError(f'the optimiser exited with status {event.returncode} (its reason is in its output above)')
    if context.is_shutdown:
        return [LogInfo(msg='the tuning was interrupted; its checkpoint stays (resume:=true continues it)')]
    return [LogInfo(msg='the tuning finished'), EmitEvent(event=Shutdown(reason='the tuning finished'))]


def _helper_ended(event, context):
    if not context.is_shutdown:
        name = event.action.node_name.lstrip('/') if event.action.is_node_name_fully_specified() else 'pair'
        raise RuntimeError(f'the {name} exited with status {event.returncode} before the '
                           'tuning ended (its reason is in its output above)')


def _nodes(context):
    unknown = sorted(set(context.launch_configurations) - set(OWN_ARGUMENTS))
    if unknown:
        raise RuntimeError(f'unknown launch argument {unknown[0]!r}; the arguments are {", ".join(OWN_ARGUMENTS)}')
    config = PathJoinSubstitution([FindPackageShare('dronetune_ros'), 'config']).perform(context)
    experiment = LaunchConfiguration('experiment').perform(context) or f'{config}/paper.yaml'
    namespace = LaunchConfiguration('namespace').perform(context)
    prefix = LaunchConfiguration('lockstep_prefix').perform(context)
    sim_time = LaunchConfiguration('use_sim_time').perform(context)
    overrides = {'simulator': [], 'controller': [], 'optimiser': ['-p', 'launcher:=ros2 launch']}
    for argument, (node, _, _) in RUN_ARGUMENTS.items():
        value = LaunchConfiguration(argument).perform(context)
        if value:
            overrides[node] += ['-p', f'{argument}:={value}']

    def node(executable, **options):
        return Node(package='dronetune_ros', executable=executable, namespace=namespace, exec_name=executable,
                    parameters=[f'{config}/quadrotor.yaml', experiment],
                    ros_arguments=[*overrides[executable], '-p', f'use_sim_time:={sim_time}'],
                    remappings=[('/clock', 'clock')] if namespace.strip('/') else [], output='screen', **options)

    pair = LaunchConfiguration('pair').perform(context).lower()
    if pair not in ('true', 'false'):
        raise RuntimeError(f"launch argument 'pair' must be true or false, got {pair!r}")
    if pair == 'true':
        overrides['pair'] = overrides['simulator'] + overrides['controller']  # each node takes its own
        helpers = [node('pair', prefix=prefix or None)]
    else:
        helpers = [node(name, name=name, prefix=prefix or None) for name in ('simulator', 'controller')]
    optimiser = node('optimiser', name='optimiser')
    return [*helpers, optimiser,
            RegisterEventHandler(OnProcessExit(target_action=optimiser, on_exit=_optimiser_ended)),
            *(RegisterEventHandler(OnProcessExit(target_action=helper, on_exit=_helper_ended)) for helper in helpers)]


def generate_launch_description():
    arguments = [
        DeclareLaunchArgument('experiment', default_value='',
                              description='experiment parameter file (default: config/paper.yaml)'),
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the three nodes'),
        DeclareLaunchArgument('use_sim_time', default_value='false', description='every node follows /clock'),
        DeclareLaunchArgument('pair', default_value='true',
                              description='the simulator and controller in one process (false: each in its own)'),
        DeclareLaunchArgument('lockstep_prefix', default_value='',
                              description='command prefix of the simulator and controller'),
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, (_, default, description) in RUN_ARGUMENTS.items()),
    ]
    return LaunchDescription([*arguments, OpaqueFunction(function=_nodes)])
