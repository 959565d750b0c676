"""control.experiments: named runs of the toolkit, with no command line (layer L3).

:mod:`~control.experiments.scenarios` is the one registry of runnable scenarios (the thesis'
circles, line and excitation, the kinematic experiments, teach-and-repeat, yielding);
:mod:`~control.experiments.faults` the fault-injection matrices with their a-priori bounds;
:mod:`~control.experiments.sweep` the gain maps on local processes or Dask;
:mod:`~control.experiments.teach` teach and repeat; :mod:`~control.experiments.yielding` goals
that yield to a push; :mod:`~control.experiments.kinematic` the kinematic simulations of the
thesis; :mod:`~control.experiments.bench` the benchmark.  Import the submodule you need.
"""

__all__: list[str] = []
