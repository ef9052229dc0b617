"""The mechanics of the paper: creep law, wheel mode, squeal criterion and rail-surface humidity.

- :mod:`.contact` -- the lateral creep-force law f(xi) of eq (4) and its slope;
- :mod:`.dynamics` -- the wheel mode of eqs (1)-(5): system damping S, system parameter X (eq 7);
- :mod:`.nonlinear` -- beyond the linearisation: the nonlinear modal simulation;
- :mod:`.probability` -- the squeal criterion (eqs 6, 8) and the complex model's moments
  (eqs 10-13), Monte Carlo checks of the closed forms, speed laws;
- :mod:`.simple_complex` -- the simplified model (eq 9) against the complex one;
- :mod:`.psychrometrics` -- dew point and the relative humidity at a surface;
- :mod:`.railtemperature` -- assumptions for the rail's temperature above the air's.

May import: the core modules, :mod:`squeal.cache` and :mod:`squeal.io`. Not :mod:`squeal.stats`.
"""
