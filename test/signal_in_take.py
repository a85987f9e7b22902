"""Runs a module as ``python -m`` does, with SIGINT sent to this process the first time rclpy builds a
``CLASS`` while it takes a message: the signal lands inside the take (the instant that, once, turned the
signal's exception into a RuntimeError of rclpy's C++ layer: CI, 2026-12-24).

    python signal_in_take.py PACKAGE.MODULE:CLASS MODULE [ARGS...]
"""
import importlib
import os
import runpy
import signal
import sys


def main() -> None:
    where, module, *args = sys.argv[1:]
    path, name = where.split(':')
    cls = getattr(importlib.import_module(path), name)
    init, sent = cls.__init__, []

    def init_then_signal(self, *a, **kw):
        # rclpy's C++ take calls the class with no Python frame between it and the function that took
        if not sent and 'take' in sys._getframe(1).f_code.co_name:
            sent.append(True)
            os.kill(os.getpid(), signal.SIGINT)
        init(self, *a, **kw)

    cls.__init__ = init_then_signal
    sys.argv = [module, *args]
    runpy.run_module(module, run_name='__main__', alter_sys=True)


if __name__ == '__main__':
    main()
