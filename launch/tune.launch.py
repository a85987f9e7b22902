"""One tuning: the simulator, controller and optimiser nodes (``ros2 launch dronetune_ros tune.launch.py``).

Arguments (``name:=value``; an empty value keeps what the experiment file says):

- ``experiment``: the experiment parameter file (default config/paper.yaml), read after
  config/quadrotor.yaml, which holds the drone under ``/**``;
- ``namespace`` (e.g. ``/w0``): for tunings side by side; the nodes then keep their own clock
  (``<namespace>/clock``, remapped to their ``/clock``) and the run id starts with the namespace;
- ``resume``, ``overwrite`` (true/false), ``output_dir``, ``run_id``, ``seed``, ``record``: the optimiser's run keys;
- ``publish_clock`` (simulator), ``use_sim_time`` (every node);
- ``lockstep_prefix`` (e.g. ``'taskset -c 1'``): command prefix of the simulator and controller, so
  that they share one CPU (see docs/ros.md).

Overrides reach the nodes as ``-p name:=value``, which the nodes apply over every parameter file.
The launch ends when the optimiser does, with the optimiser's exit status in the shutdown reason.
"""
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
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


def _on_exit(event, context):
    return [EmitEvent(event=Shutdown(reason=f'the optimiser exited with status {event.returncode}'))]


def _nodes(context):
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
    for node in overrides:
        overrides[node] += ['-p', f'use_sim_time:={sim_time}']

    def node(name, **options):
        return Node(package='dronetune_ros', executable=name, name=name, namespace=namespace,
                    parameters=[f'{config}/quadrotor.yaml', experiment], ros_arguments=overrides[name],
                    remappings=[('/clock', 'clock')] if namespace.strip('/') else [], output='screen', **options)

    optimiser = node('optimiser')
    return [node('simulator', prefix=prefix or None), node('controller', prefix=prefix or None), optimiser,
            RegisterEventHandler(OnProcessExit(target_action=optimiser, on_exit=_on_exit))]


def generate_launch_description():
    arguments = [
        DeclareLaunchArgument('experiment', default_value='',
                              description='experiment parameter file (default: config/paper.yaml)'),
        DeclareLaunchArgument('namespace', default_value='', description='namespace of the three nodes'),
        DeclareLaunchArgument('use_sim_time', default_value='false', description='every node follows /clock'),
        DeclareLaunchArgument('lockstep_prefix', default_value='',
                              description='command prefix of the simulator and controller'),
        *(DeclareLaunchArgument(name, default_value=default, description=description)
          for name, (_, default, description) in RUN_ARGUMENTS.items()),
    ]
    return LaunchDescription([*arguments, OpaqueFunction(function=_nodes)])
