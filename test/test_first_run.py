"""The first run after an install, as the README's set-up does it: with the kernels compiled by the
set-up's warm-up, the nodes start within the optimiser's default startup_timeout. Without it a fresh
machine's first `make tune` failed (the pair compiled for longer than the 30 s the optimiser waits)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

from patience import patience
from support import experiment

ROOT = Path(__file__).resolve().parents[1]


def test_after_the_warm_up_a_fresh_copy_tunes_with_the_default_startup_timeout(tmp_path):
    copy = tmp_path / 'fresh'
    shutil.copytree(ROOT / 'dronetune_ros', copy / 'dronetune_ros', ignore=shutil.ignore_patterns('__pycache__'))
    shutil.copytree(ROOT / 'config', copy / 'config')
    env = {**os.environ, 'PYTHONPATH': str(copy)}
    warm = subprocess.run([sys.executable, '-m', 'dronetune_ros.model.warm'], capture_output=True, text=True,
                          env=env, timeout=patience(600), cwd=copy)
    assert warm.returncode == 0 and 'kernels compiled or loaded' in warm.stderr, warm.stderr
    assert list((copy / 'dronetune_ros' / 'model' / '__pycache__').glob('kernel.*.nbi'))   # the cache is the copy's
    exp = experiment(tmp_path, 'exp', 2)   # the optimiser's startup_timeout stays the default
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out',
                          str(tmp_path / 'out'), '--namespace', f'/first_{os.getpid()}'], capture_output=True,
                         text=True, env=env, timeout=patience(600), cwd=copy)
    assert run.returncode == 0, run.stderr[-1500:]
    assert 'chosen by' in run.stdout
