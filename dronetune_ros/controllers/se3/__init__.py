"""The geometric SE(3) tracking controller (Lee, Leok and McClamroch 2010) as a controller family, the research
user's outer and inner loops in one law: its gains, its law in the kernel, its episodes. RotorPy's
``SE3Control`` (UPenn, MIT licence) is the reference its defaults and arithmetic follow (docs/missions.md)."""
from . import margins, parameters, rollout, tuning  # noqa: F401  (the family's parts)

STACK, VERSION = 'SE(3)', "RotorPy's SE3Control"
#: What the defaults are called as a run's reference.
REFERENCE = "RotorPy's SE3Control gains"
#: The file a run writes beside best_gains.yaml, and how to use it.
GAINS_FILE, GAINS_KIND = 'best_gains_se3.yaml', "RotorPy SE3Control gains (kp_pos, kd_pos, kp_att, kd_att)"
LOAD = ("In RotorPy: controller = SE3Control(quad_params) with quad_params['kp_att'] and ['kd_att'] set to these, "
        'then controller.kp_pos and controller.kd_pos set to these arrays.')
gains_text = parameters.text
