"""Physics-based simulator of fin-actuated underwater vehicles (the built-in robots' data).

Modules: :mod:`~dadyn.sim.params` (per-robot hydrodynamics, settings), :mod:`~dadyn.sim.body`
(mass, added mass, damping), :mod:`~dadyn.sim.fins` (fin geometry, mean thrust),
:mod:`~dadyn.sim.integrate` (numba RK4 kernel), :mod:`~dadyn.sim.reference` (the same
right-hand side in numpy), :mod:`~dadyn.sim.sensors`, :mod:`~dadyn.sim.scenarios`,
:mod:`~dadyn.sim.simulate` (one recording), :mod:`~dadyn.sim.labels` (its labels and clean
labels), :mod:`~dadyn.sim.dataset` (datasets and the cache),
:mod:`~dadyn.sim.gap` (domain-gap statistics) and :mod:`~dadyn.sim.calibrate` (the figures of
docs/simulator.md).
"""

from dadyn.sim.version import SIM_VERSION

__all__ = ["SIM_VERSION"]
