"""The thesis' functional-link network controller (thesis ch. 2, Figure 2-2, eqs. (45)–(64)).

Four subnets — inertia, Coriolis, gravity, friction — each a weight matrix ``Ŵ_s`` (n_basis × n)
on a basis set ``φ_s(x)`` generated from the arm's own Lagrangian dynamics, adapted on line by
thesis eq. (57) with the e-modification of Appendix B.  The dynamics are expanded exactly in a
trigonometric-polynomial algebra (:mod:`.trig`, the package's own, no computer algebra system);
sympy renders and compiles the same bases (:meth:`.Bases.expressions`, :meth:`.Bases.lambdified`,
imported only there, never on the controller's path), and a test checks the two agree:

* :mod:`.trig`: exact trigonometric polynomials of the joint coordinates (Fourier modes);
* :mod:`.expansion`: M(θ)v, C(θ, θ̇)w, G(θ) of a :class:`~youbot_model.poe.PoEModel` expanded into
  independent functions with coefficients linear in the inertial parameters;
* :mod:`.cache`: the expansion on disk, keyed by the kinematics;
* :mod:`.bases`: the basis sets evaluated in numpy (rendered and compiled by sympy on request);
* :mod:`.gains`: the adaptation gains F per weight;
* :mod:`.controller`: :class:`ThesisFLNController` (``--controller thesis-fln``).
"""

from control.core.thesis_fln.bases import SUBNET_NAMES, Bases
from control.core.thesis_fln.cache import CACHE_ENV, cache_directory, cache_path, load_expansion, model_key
from control.core.thesis_fln.controller import FLNOptions, ThesisFLNController
from control.core.thesis_fln.expansion import Expansion, expand
from control.core.thesis_fln.gains import FLNGains, fln_adaptation_gains

__all__ = ["CACHE_ENV", "SUBNET_NAMES", "Bases", "Expansion", "FLNGains", "FLNOptions", "ThesisFLNController",
           "cache_directory", "cache_path", "expand", "fln_adaptation_gains", "load_expansion", "model_key"]
